"""The laboratory rock-dam breaks (../shared/validation/README.md): the free surface against the measured
profiles. The model (METHOD section 1) fills the pores with water particles at full density, so the
water that enters the dam raises the surface there by its volume, not by volume / n_w: the
measured surface in and around the dam stands higher (docs/validation.md#porous_dam_breaks)."""
import json

import numpy as np
import pytest

from pisph.studies import validation_dir
from pisph.surface_profiles import compare_run, lab_profiles
from test_parallel import _mpirun

# RMS [mm] measured on 2026-12-17 (dx 4 / 5 mm, 1 rank), the later times; the bound below is 1.25 times the
# largest: a regression guard, not an accuracy claim (the storage error above is 15-20 mm)
MEASURED_RMS_MM = {"porous_dam_break_liu1999": 32.6, "porous_dam_break_lin1998": 40.3}
pytestmark = pytest.mark.skipif(not validation_dir().is_dir(), reason="needs ../shared/validation (the lab data)")


@pytest.mark.parametrize("case", sorted(MEASURED_RMS_MM))
def test_lab_profiles_are_read(case):
    profiles = lab_profiles(validation_dir() / case)
    assert min(profiles) == 0.0 and len(profiles) in (6, 12)
    for data in profiles.values():
        assert data.shape[1] == 2 and np.all((data[:, 1] > 0.0) & (data[:, 1] < 0.4))


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(MEASURED_RMS_MM))
def test_dam_break_free_surface_against_the_measurements(tmp_path, case):
    result = _mpirun(2, "-m", "pisph", "case", case, "--out", tmp_path, timeout=3000)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    # the model's own water budget: no particle lost, the summation volume within 0.5 %
    assert abs(summary["volume_final"] / summary["volume_initial"] - 1.0) < 0.005
    rows = compare_run(tmp_path, validation_dir() / case)
    first, later = rows[0], rows[1:]
    assert first["time"] == 0.0
    # the start: the digitised points scatter by about 2 mm and the lattice puts the downstream water
    # 2-4 mm below the digitised level (0.022-0.026 m read as 0.020 / 0.025 m)
    assert first["rms_m"] < 0.005
    assert len(later) == len(lab_profiles(validation_dir() / case)) - 1
    assert max(r["rms_m"] for r in later) < 1.25e-3 * MEASURED_RMS_MM[case]
