"""The command line and the Python API in plain `python`, as a user runs them."""
import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _pisph(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "pisph", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def test_list_names_the_cases():
    result = _pisph("list")
    assert result.returncode == 0
    assert {"still_water", "dam_break"} <= set(result.stdout.split())


def test_case_with_overrides_writes_its_output(tmp_path):
    result = _pisph("case", "dam_break", "t_end=0.02", "dx=0.0146", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["time"] == 0.02 and summary["failure"] is None
    info = json.loads((tmp_path / "run_info.json").read_text())
    assert info["scene"]["dx"] == 0.0146 and info["ranks"] == 1
    assert (tmp_path / "particles.h5").is_file() and (tmp_path / "timeseries.csv").is_file()


def test_stability_names_the_growing_surface_mode():
    # solitary_flat under the paper's scheme (gui2015) at h = 1.3 dx: the second-layer creep of the paper's
    # time scheme, 0.98 % per step (test_stability.py); the case as it is (the default scheme): none grows.
    grows = _pisph("stability", "solitary_flat", "scheme=gui2015")
    assert grows.returncode == 0, grows.stderr
    growth = re.search(r"a surface mode grows by ([0-9.]+)% per step", grows.stdout)
    assert growth and 0.75 < float(growth.group(1)) < 1.25  # measured 0.98 %; the bound: the mode, not its digits
    still = _pisph("stability", "solitary_flat")
    assert still.returncode == 0 and "no surface mode grows" in still.stdout


def test_scene_file_and_petsc_options(tmp_path):
    scene = tmp_path / "box.toml"
    scene.write_text(textwrap.dedent("""
        name = "box"
        dx = 0.02
        t_end = 0.02
        [tank]
        length = 0.4
        height = 0.3
        [[fluid]]
        x_min = 0.0
        x_max = 0.4
        z_min = 0.0
        z_max = 0.2
    """))
    result = _pisph("run", str(scene), "--out", str(tmp_path / "out"), "-ksp_monitor", "-log_view")
    assert result.returncode == 0, result.stderr
    assert "KSP Residual norm" in result.stdout  # -ksp_monitor reached PETSc
    assert "pisph_ppe_assembly" in result.stdout and "KSPSolve" in result.stdout  # our stages in -log_view


def test_bad_input_is_one_line_naming_the_cause(tmp_path):
    for args, expected in [(("case", "dam_break", "dx=-1"), "dx: must be a positive number"),
                           (("case", "dam_break", "tank.width=2"), "tank.width: unknown key"),
                           (("case", "no_such_case"), "unknown case"),
                           (("run", str(tmp_path / "missing.toml")), "does not exist")]:
        result = _pisph(*args)
        assert result.returncode == 2
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and expected in lines[0], result.stderr


def test_python_api_in_plain_python(tmp_path):
    script = textwrap.dedent(f"""
        import pisph
        scene = pisph.load_case("still_water", dx=0.02, t_end=0.05)
        sim = pisph.Simulation(scene)
        sim.step()
        sim.run()
        fields = sim.fields()
        assert {{"x", "z", "u", "w", "p", "rho", "kind", "gid"}} <= set(fields)
        print(round(sim.time, 6), fields["x"].size)
    """)
    result = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    time, count = result.stdout.split()
    assert float(time) == 0.05 and int(count) > 1000
    assert not any(tmp_path.iterdir())  # the API without output_dir writes nothing


def test_an_output_folder_holding_a_run_is_refused_unless_overwrite(tmp_path):
    first = _pisph("case", "dam_break", "t_end=0.01", "dx=0.0146", "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    again = _pisph("case", "dam_break", "t_end=0.01", "dx=0.0146", "--out", str(tmp_path))
    assert again.returncode == 2
    assert again.stderr.strip().endswith("pass --overwrite to replace it, or another --out")
    assert "holds an earlier run" in again.stderr and "Traceback" not in again.stderr
    replaced = _pisph("case", "dam_break", "t_end=0.01", "dx=0.0146", "--out", str(tmp_path), "--overwrite")
    assert replaced.returncode == 0, replaced.stderr


def test_an_output_folder_under_a_file_is_a_clean_error(tmp_path):
    (tmp_path / "file").write_text("not a folder")
    result = _pisph("case", "dam_break", "t_end=0.01", "dx=0.0146", "--out", str(tmp_path / "file" / "out"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"output folder {tmp_path / 'file' / 'out'} cannot be made" in result.stderr


def test_xdmf_index_names_datasets_that_exist(tmp_path):
    import xml.etree.ElementTree as ET

    import h5py
    result = _pisph("case", "dam_break", "t_end=0.02", "dx=0.0146", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    root = ET.parse(tmp_path / "particles.xmf").getroot()
    grids = root.findall("./Domain/Grid/Grid")
    with h5py.File(tmp_path / "particles.h5", "r") as h5:
        assert len(grids) == len(h5["frames"]) >= 2
        for grid in grids:
            count = int(grid.find("Topology").get("NumberOfElements"))
            items = grid.findall(".//DataItem")
            assert len(items) == 3 + 8  # x, z, zeros; u w p rho kind free_surface gid zone
            for item in items:
                filename, dataset = item.text.split(":")
                assert filename == "particles.h5"
                assert h5[dataset].shape == (int(item.get("Dimensions")),) == (count,)
            frame = h5[grid.find("Geometry/DataItem").text.split(":")[1].rsplit("/", 1)[0]]
            assert float(grid.find("Time").get("Value")) == frame.attrs["time"]


def test_progress_lines_in_a_log_and_none_with_quiet(tmp_path):
    # stderr is a pipe here, so progress comes as log lines (every 10 s, and at the end), tagged with the rank
    result = _pisph("case", "dam_break", "t_end=0.02", "dx=0.0146", "--out", str(tmp_path / "a"))
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if "t = 0.02 / 0.02 s (100 %)" in line]
    assert len(lines) == 1 and "[rank 0/1]" in lines[0] and "PPE" in lines[0] and "left" in lines[0]
    quiet = _pisph("case", "dam_break", "t_end=0.02", "dx=0.0146", "--out", str(tmp_path / "b"), "--quiet")
    assert quiet.returncode == 0 and "(100 %)" not in quiet.stderr
