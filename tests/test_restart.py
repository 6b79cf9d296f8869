"""Checkpoints and restarts (`pisph/checkpoint.py`): a run killed after a checkpoint and restarted repeats
the uninterrupted run bit for bit on the same ranks, and to the PPE tolerance on others."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from test_parallel import ENV, ROOT, _mpirun

# t_end: long enough past the first checkpoint (0.2 s) that the run is still going when it is killed 0.3 s (wall) later
# (with t_end = 1.0 and a second, this machine finished the run before the kill: 1 s of it in 1.1 s of wall)
# both solves of a step to 1e-8 (`test_two_rank_checkpoint_restarted_on_one_rank`)
CASE = ("solitary_flat", "t_end=1.5", "dx=0.01", "solver.ksp_rtol=1e-8", "solver.correction_rtol=1e-8",
        "solver.correction_max_it=500", "output.checkpoint_interval=0.2", "output.interval=0.1")


def _gauges(directory):
    return np.loadtxt(directory / "gauges.csv", delimiter=",", skiprows=1)


def _killed_after_checkpoint(directory):
    """A 2-rank run of CASE killed with SIGKILL once its first checkpoint is on disk."""
    command = ["mpirun", "-n", "2", "--oversubscribe", "--quiet", sys.executable, "-m", "pisph", "case", *CASE,
               "--out", str(directory), "--quiet"]
    run = subprocess.Popen(command, cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)
    deadline = time.time() + 300
    while not (directory / "checkpoint.h5").is_file():
        assert run.poll() is None and time.time() < deadline, "no checkpoint before the run ended"
        time.sleep(0.1)
    time.sleep(0.3)  # let it run on past the checkpoint: the restart must drop what came after
    _kill_session(run.pid)
    run.wait(timeout=30)
    assert not (directory / "summary.json").is_file()


def _kill_session(session: int) -> None:
    """SIGKILL every process of the session and wait until none is left. Open MPI puts each rank in a process group
    of its own, so killing mpirun's group left the ranks running, holding particles.h5's lock against the restart."""
    deadline = time.time() + 30
    while True:
        left = []
        for entry in os.listdir("/proc"):
            try:
                if not entry.isdigit() or os.getsid(int(entry)) != session:
                    continue
                with open(f"/proc/{entry}/stat") as stat:
                    if stat.read().rsplit(")", 1)[1].split()[0] == "Z":  # gone, not yet reaped
                        continue
                left.append(int(entry))
                os.kill(int(entry), signal.SIGKILL)
            except (ProcessLookupError, PermissionError, FileNotFoundError):
                pass
        if not left or time.time() > deadline:
            return
        time.sleep(0.05)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    directory = tmp_path_factory.mktemp("uninterrupted")
    result = _mpirun(2, "-m", "pisph", "case", *CASE, "--out", directory, "--quiet")
    assert result.returncode == 0, result.stderr
    return directory


def test_killed_run_restarted_on_the_same_ranks_repeats_it_bit_for_bit(tmp_path, uninterrupted):
    _killed_after_checkpoint(tmp_path)
    result = _mpirun(2, "-m", "pisph", "case", *CASE, "--restart", tmp_path, "--quiet")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "gauges.csv").read_bytes() == (uninterrupted / "gauges.csv").read_bytes()
    assert (tmp_path / "timeseries.csv").read_bytes() == (uninterrupted / "timeseries.csv").read_bytes()
    import h5py
    with h5py.File(tmp_path / "particles.h5") as a, h5py.File(uninterrupted / "particles.h5") as b:
        assert list(a["frames"]) == list(b["frames"])
        last = list(a["frames"])[-1]
        assert np.array_equal(a[f"frames/{last}/x"][()], b[f"frames/{last}/x"][()])


def test_two_rank_checkpoint_restarted_on_one_rank(tmp_path, uninterrupted):
    _killed_after_checkpoint(tmp_path)
    result = _mpirun(1, "-m", "pisph", "case", *CASE, "--restart", tmp_path, "--quiet")
    assert result.returncode == 0, result.stderr
    one, two = _gauges(tmp_path), _gauges(uninterrupted)
    assert one.shape == two.shape and np.array_equal(one[:, 0], two[:, 0])
    # the slabs are cut anew: each PPE solve then differs by about rtol (1e-8, both solves) times the conditioning;
    # 1e-6 m is 5e-5 of the wave's amplitude and far below what a lost or doubled particle makes (1e-3 m)
    assert np.nanmax(np.abs(one - two)) < 1e-6


def test_restart_from_another_scene_is_refused_naming_the_key(tmp_path, uninterrupted):
    import shutil
    shutil.copytree(uninterrupted, tmp_path / "run")
    result = _mpirun(1, "-m", "pisph", "case", *CASE, "dx=0.0125", "--restart", tmp_path / "run", "--quiet")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "the checkpoint is of another scene: dx (0.01 there, 0.0125 here)" in result.stderr


def test_a_run_killed_while_writing_leaves_readable_output(tmp_path):
    # snapshots every millisecond of the dam break: the kill comes while frames are being written
    import h5py
    import xml.etree.ElementTree as ET
    command = [sys.executable, "-m", "pisph", "case", "dam_break", "dx=0.0073", "output.interval=0.001", "--out",
               str(tmp_path), "--quiet"]
    run = subprocess.Popen(command, cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    index = tmp_path / "particles.xmf"
    deadline = time.time() + 300
    while not (index.is_file() and index.read_text().count("<Grid Name=\"frame") >= 10):
        assert run.poll() is None and time.time() < deadline
        time.sleep(0.05)
    run.kill()
    run.wait(timeout=30)
    grids = ET.parse(index).getroot().findall("./Domain/Grid/Grid")
    assert len(grids) >= 10
    with h5py.File(tmp_path / "particles.h5", "r") as h5:
        for grid in grids:  # every frame the index names is whole
            for item in grid.findall(".//DataItem"):
                assert h5[item.text.split(":")[1]].shape == (int(item.get("Dimensions")),)


def test_a_snapshot_read_back_is_the_state_in_memory(tmp_path):
    import h5py

    import pisph
    from pisph.output import SNAPSHOT_FIELDS
    sim = pisph.Simulation(pisph.load_case("porous_dam_break_liu1999", t_end=0.004), output_dir=tmp_path)
    sim.run()
    fields = sim.fields()
    order = np.argsort(fields["gid"])
    with h5py.File(tmp_path / "particles.h5", "r") as h5:
        last = h5[f"frames/{sorted(h5['frames'])[-1]}"]
        assert last.attrs["time"] == sim.time and last.attrs["step"] == sim.step_count
        for name in SNAPSHOT_FIELDS:  # every field, bit for bit, in gid order (free_surface as 0/1)
            assert np.array_equal(last[name][()], fields[name][order].astype(last[name].dtype)), name
    assert (fields["zone"] == 0).any()  # the porous dam's particles carry their zone
    sim.close()
