"""Studies (`pisph.studies`): a failed run of a study that records failures is a result, not its end."""
import json

import pytest

from pisph import studies
from pisph.errors import SimulationError

# a dam break whose PPE cannot converge in one GMRES iteration: it fails at its first step
FAILING = studies.Run("bad", "dam_break", {"t_end": 0.01, "dx": 0.0146, "solver.ksp_max_it": 1})


def test_a_recorded_failure_is_kept_and_not_run_again(tmp_path, monkeypatch):
    reports = []
    study = studies.Study((FAILING,), lambda out, runs: reports.append(runs) or [], failures_recorded=True)
    monkeypatch.setitem(studies.STUDIES, "failing", study)
    studies.run_study("failing", tmp_path)
    summary = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert summary["failure"] and summary["failure_recorded"] is True
    assert studies._finished(tmp_path / "bad")  # resuming does not run it again
    assert reports == [(FAILING,)]  # the report ran, over the failed run too


def test_a_failure_ends_a_study_that_does_not_record_them(tmp_path, monkeypatch):
    monkeypatch.setitem(studies.STUDIES, "failing", studies.Study((FAILING,), lambda out, runs: []))
    with pytest.raises(SimulationError, match="study failing: run bad failed"):
        studies.run_study("failing", tmp_path)
    assert not studies._finished(tmp_path / "bad")


def test_every_study_run_builds():
    # a run that cannot be built (a dx that leaves the tank or a floor step off the lattice) would stop its
    # study hours in; the particles of every run of every study are built here
    from pisph.cases import load_case
    from pisph.geometry import build_particles
    for name, study in studies.STUDIES.items():
        for run in study.runs:
            scene = load_case(run.case, **run.overrides)
            assert len(build_particles(scene)) > 0, (name, run.label)
