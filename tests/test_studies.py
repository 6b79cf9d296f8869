"""Studies (`pisph.studies`): a failed run of a study that records failures is a result, not its end."""
import json
import re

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


def test_a_run_stopped_part_way_goes_on_from_its_checkpoint(tmp_path, monkeypatch, caplog):
    # A study run stopped after its first checkpoint (t = 0.05 s of 0.1 s) goes on from it when the study is
    # run again, and ends as the uninterrupted run does (a restart on the same ranks repeats it bit for bit,
    # checkpoint.py): the same steps, the same final volume and largest kinetic energy.
    import pisph
    monkeypatch.setattr(studies, "CHECKPOINT_INTERVAL", 0.05)
    run = studies.Run("r", "dam_break", {"t_end": 0.1, "dx": 0.0146})
    monkeypatch.setitem(studies.STUDIES, "short", studies.Study((run,), lambda out, runs: []))
    studies.run_study("short", tmp_path / "whole")
    whole = json.loads((tmp_path / "whole" / "r" / "summary.json").read_text())
    scene = pisph.load_case("dam_break", t_end=0.1, dx=0.0146, **{"output.checkpoint_interval": 0.05})
    sim = pisph.Simulation(scene, output_dir=tmp_path / "stopped" / "r")

    class Stop(Exception):
        pass

    class Kill:  # stops the run at t = 0.07 s as a kill would (its t_end, which sets the steps, stays 0.1 s)
        def update(self, time, *args):
            if time > 0.07:
                raise Stop()
    with pytest.raises(Stop):
        sim.run(progress=Kill())
    sim.close()
    assert not studies._finished(tmp_path / "stopped" / "r")
    with caplog.at_level("INFO", logger="pisph.studies"):
        studies.run_study("short", tmp_path / "stopped")
    # not run again from the start: from the checkpoint at the first step past 0.05 s
    assert re.search(r"r goes on from its checkpoint at t = 0\.0[56]", caplog.text), caplog.text
    resumed = json.loads((tmp_path / "stopped" / "r" / "summary.json").read_text())
    assert resumed["time"] == pytest.approx(0.1)
    for key in ("steps", "volume_final", "max_kinetic_energy"):
        assert resumed[key] == whole[key], key


def test_runs_picks_part_of_a_study_and_refuses_a_pattern_that_matches_nothing():
    from pisph.errors import SceneError
    runs = studies.STUDIES["tradeoff"].runs
    picked = studies.selected(runs, "breakwater/dx0.005, porous_bed/courant*")
    assert [r.label for r in picked] == [r.label for r in runs  # in the study's order, each once
                                         if r.label == "breakwater/dx0.005" or r.label.startswith("porous_bed/courant")]
    assert studies.selected(runs, None) == runs
    with pytest.raises(SceneError, match=r"--runs: 'breakwater/dx0\.002' matches no run"):
        studies.selected(runs, "breakwater/base,breakwater/dx0.002")
