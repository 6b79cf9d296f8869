"""Two ranks give the one-rank physics (issue: many ranks). Each test starts `mpirun -n 2`."""
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
MPI_DIR = Path(__file__).resolve().parent / "mpi"
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
       "OMPI_MCA_rmaps_base_oversubscribe": "1", "PYTHONPATH": str(ROOT)}
pytestmark = pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs Open MPI's mpirun")


def _mpirun(ranks, *args, timeout=600):
    """Run under mpirun, which ends the job itself after `timeout` seconds (MPIEXEC_TIMEOUT; killing
    mpirun from here would leave its ranks spinning in a collective call, in their own process group)."""
    command = ["mpirun", "-n", str(ranks), "--oversubscribe", "--quiet", sys.executable, *map(str, args)]
    env = {**ENV, "MPIEXEC_TIMEOUT": str(int(timeout))}
    return subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout + 30)


def _state(tmp_path, ranks, steps, *overrides):
    out = tmp_path / f"state_{ranks}.npz"
    result = _mpirun(ranks, MPI_DIR / "dam_break_state.py", steps, out, *overrides)
    assert result.returncode == 0, result.stderr
    data = dict(np.load(out))
    order = np.argsort(data["gid"])
    return {k: (v[order] if getattr(v, "ndim", 0) == 1 else v) for k, v in data.items()}


@pytest.mark.parametrize("variant", [(), ("variant.surface_condition=robin",)], ids=["dirichlet", "robin"])
def test_two_ranks_equal_one_rank_particle_by_particle(tmp_path, variant):
    # 200 steps of the dam break (20 across, to t = 0.22 s, just before the wall impact) with
    # ksp_rtol = correction_rtol = 1e-10. The ranks build different AMG hierarchies, so each PPE solve differs
    # from the serial one by up to about rtol x cond(A) relative (1e-9 here), and nothing else
    # differs. Measured after 200 steps: 1.5e-9 m in position (2e-7 dx), 2e-8 of the largest
    # speed, 7e-8 of the largest pressure. The bounds below allow 50-100 times that, and stay
    # far below what a wrong halo or a lost particle does (percent-level changes at once). Under `impact`: under
    # `pisph` shifting amplifies the solves' round-off difference by about 1.15 a step, to 0.1 dx after these 200
    # steps (1e-4 dx without shifting; docs/validation.md#two-ranks). With the "robin" surface condition too: its
    # surface rows reach across the slab cut, and the spray's flags and the rows' directions come from the halo.
    overrides = ("dx=0.0073", "scheme=impact", "solver.ksp_rtol=1e-10", "solver.correction_rtol=1e-10",
                 "solver.correction_max_it=500", *variant)
    one, two = _state(tmp_path, 1, 200, *overrides), _state(tmp_path, 2, 200, *overrides)
    assert int(two["ranks"]) == 2
    assert np.array_equal(one["gid"], two["gid"])
    assert float(two["time"]) == pytest.approx(float(one["time"]), rel=1e-9)
    dx = 0.0073
    assert np.abs(one["x"] - two["x"]).max() < 1e-5 * dx
    assert np.abs(one["z"] - two["z"]).max() < 1e-5 * dx
    speed = np.hypot(one["u"], one["w"]).max()
    assert np.abs(one["u"] - two["u"]).max() < 1e-6 * speed
    assert np.abs(one["w"] - two["w"]).max() < 1e-6 * speed
    assert np.abs(one["p"] - two["p"]).max() < 1e-6 * np.abs(one["p"]).max()


def test_migration_keeps_every_particle_and_the_mass(tmp_path):
    # 600 steps (to t ~ 0.45 s): the surge crosses the slab cut, hits the wall and comes back.
    state = _state(tmp_path, 2, 600, "dx=0.0073")
    assert int(state["steps_with_migration"]) > 50  # particles changed rank on many steps
    # The surge carries particles across the cut; the slabs are re-cut when the imbalance passes
    # 10 % (checked every 50 steps), so it ends within 10 % plus what 50 steps of flow move.
    assert int(state["rebalances"]) >= 1
    assert float(state["imbalance"]) < 0.15
    assert int(state["n_fluid_final"]) == int(state["n_fluid_initial"])
    assert np.unique(state["gid"]).size == state["gid"].size  # no particle duplicated or lost
    serial_mass = float(np.sum(_state(tmp_path, 1, 1, "dx=0.0073")["mass"]))
    assert float(np.sum(state["mass"])) == pytest.approx(serial_mass, rel=1e-13)  # summation order only


@pytest.mark.parametrize("how,code", [("blowup", 3), ("exception", 1)])
def test_failure_on_one_rank_ends_both(how, code, tmp_path):
    start = time.monotonic()
    result = _mpirun(2, MPI_DIR / "fail_on_one_rank.py", how, tmp_path, timeout=120)
    elapsed = time.monotonic() - start
    assert result.returncode == code
    assert elapsed < 60  # startup and numba load included; a hang would hit the 120 s timeout
    # from the failure to the end of the job on both ranks: within 10 s (measured about 1 s)
    assert time.time() - float((tmp_path / "injected.txt").read_text()) < 10.0
    if how == "blowup":
        # the same one-line message on both ranks
        messages = [(tmp_path / f"rank{rank}.txt").read_text() for rank in (0, 1)]
        assert messages[0] == messages[1] and "blow-up" in messages[0] and "\n" not in messages[0]
        # what was written before the failure is whole: the snapshots, their XDMF index, the summary
        import h5py
        with h5py.File(tmp_path / "out" / "particles.h5", "r") as h5:
            frames = list(h5["frames"])
            assert frames and h5[f"frames/{frames[-1]}/x"].shape[0] > 0
        assert (tmp_path / "out" / "particles.xmf").read_text().count("<Grid Name=\"frame") == len(frames)
        assert "blow-up" in json.loads((tmp_path / "out" / "summary.json").read_text())["failure"]
    else:
        assert "pisph: rank 1 failed: RuntimeError: injected failure on rank 1" in result.stderr


def test_stability_on_two_ranks_is_refused_on_both_without_a_hang():
    # one line on rank 0, exit status 2 on every rank, no collective call left waiting (timeout 120 s)
    result = _mpirun(2, "-m", "pisph", "stability", "still_water", timeout=120)
    assert result.returncode == 2
    assert result.stderr.count("pisph: stability runs on one rank") == 1


def test_cli_on_two_ranks_writes_one_output(tmp_path):
    result = _mpirun(2, "-m", "pisph", "case", "dam_break", "t_end=0.02", "dx=0.0146", "--out", tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ranks"] == 2 and summary["failure"] is None
    import h5py
    with h5py.File(tmp_path / "particles.h5") as h5:
        last = h5["frames"][sorted(h5["frames"])[-1]]
        gid = last["gid"][:]
        assert gid.size == summary["n_particles"] and np.array_equal(gid, np.arange(gid.size))  # no halo copies


@pytest.mark.parametrize("ranks", [1, 2])
def test_periodic_poiseuille_reaches_the_parabolic_profile(tmp_path, ranks):
    # Periodic channel, 20 particles across, body-force driven, 3 s (7 decay times of the slowest
    # start-up mode): the criterion is 2 % of the centre-line velocity everywhere.
    # Measured on one rank: 0.6 %.
    out = tmp_path / "poiseuille.json"
    result = _mpirun(ranks, MPI_DIR / "poiseuille_profile.py", out)
    assert result.returncode == 0, result.stderr
    summary = json.loads(out.read_text())
    assert summary["ranks"] == ranks and summary["time"] == pytest.approx(3.0)
    assert summary["n_unique"] == summary["n_total"]  # periodic images are never output
    assert summary["max_error"] < 0.02
    assert summary["max_w"] < 0.02  # the flow stays parallel to the walls


@pytest.mark.slow  # 40 s; the particle-by-particle test covers the halo sums in the default suite
def test_gauges_on_a_slab_cut_read_the_same_on_two_ranks_as_on_one(tmp_path):
    # A solitary wave (A/d = 0.2, dx = d/10, to t = 2.3 s, ksp_rtol = 1e-10) passes instruments placed on
    # the cut between the two slabs, where the sums run over particles of both ranks. As in the
    # particle-by-particle test above, the runs may differ by what the PPE tolerance lets through
    # (1e-9 relative); measured (filtered PPE positions, projected update, no shifting): 2e-13 m in
    # elevation (of 0.020 m), 4e-8 Pa of 610 Pa at the probe.
    # The bounds (1e-9 m, 1e-4 Pa) are 1000 times that; a particle counted twice or missed at the cut
    # changes the column by dx^2 W1 ~ 1e-3 m at once.
    runs = {}
    for ranks in (1, 2):
        out = tmp_path / f"gauges_{ranks}.npz"
        result = _mpirun(ranks, MPI_DIR / "flume_gauges.py", out)
        assert result.returncode == 0, result.stderr
        runs[ranks] = dict(np.load(out))
    one, two = runs[1], runs[2]
    assert two["cuts"][1] == pytest.approx(float(two["gauge_x"]))  # the gauges do sit on the cut
    assert np.array_equal(one["time"], two["time"])
    assert np.nanmax(one["gauge"]) > 0.015  # the wave did pass the gauge
    for key in ("gauge", "nearest", "crest", "envelope"):
        assert np.nanmax(np.abs(one[key] - two[key])) < 1e-9, key
    assert np.abs(one["probe"] - two["probe"]).max() < 1e-4
    assert np.nanmax(np.abs(one["profile_u"] - two["profile_u"])) < 1e-9
    assert np.nanmax(np.abs(one["profile_w"] - two["profile_w"])) < 1e-9


def test_each_rank_runs_its_own_scene_on_its_own_communicator(tmp_path):
    # Simulation(comm=MPI.COMM_SELF) on each of 2 ranks, for different numbers of steps (so different
    # numbers of PPE solves): everything, the PETSc solve included, must stay on the rank's own
    # communicator. Each rank's run is then the one-rank run of the same scene, the same arithmetic
    # in the same order: the bound (1e-12 of dx, of the speed, of the pressure) is rounding only.
    # A solve on the world communicator would pair the ranks' solves (a hang, killed by the timeout,
    # or a 2N-unknown system whose tolerance couples both runs: differences of order ksp_rtol, 1e-6).
    overrides = ("dx=0.0146",)
    result = _mpirun(2, MPI_DIR / "independent_runs.py", tmp_path, "12,30", *overrides, timeout=180)
    assert result.returncode == 0, result.stderr
    for rank, steps in enumerate((12, 30)):
        mine = dict(np.load(tmp_path / f"rank{rank}.npz"))
        alone = _state(tmp_path, 1, steps, *overrides)
        assert int(mine["ranks"]) == 1
        order = np.argsort(mine["gid"])
        assert np.array_equal(mine["gid"][order], alone["gid"])
        assert float(mine["time"]) == pytest.approx(float(alone["time"]), rel=1e-12)
        assert np.abs(mine["x"][order] - alone["x"]).max() < 1e-12 * 0.0146
        assert np.abs(mine["z"][order] - alone["z"]).max() < 1e-12 * 0.0146
        speed = np.hypot(alone["u"], alone["w"]).max()
        assert np.abs(mine["u"][order] - alone["u"]).max() < 1e-12 * speed
        assert np.abs(mine["w"][order] - alone["w"]).max() < 1e-12 * speed
        assert np.abs(mine["p"][order] - alone["p"]).max() < 1e-12 * np.abs(alone["p"]).max()
