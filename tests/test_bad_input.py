"""Every broken scene and command line ends with one line naming the cause, a non-zero exit code and no
traceback (the command line, run in this process through `pisph.cli.main`)."""
import textwrap

import pytest

from pisph.cli import main

DB = ("case", "dam_break", "t_end=0.01", "dx=0.0146")  # a dam break of a few steps


def _scene_file(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(textwrap.dedent(text))
    return str(path)


TANK = """
name = "s"
dx = 0.02
t_end = 0.01
[tank]
length = 1.0
height = 0.6
"""
WATER = 'water_level = 0.3\n' + TANK

# (arguments, or a function of tmp_path giving them; text the one line must hold; exit code)
CASES = [
    (("case", "breakwater", "instruments.transmission.incident=WG9"),
     "instruments.transmission.incident: no gauge named 'WG9'", 2),
    (("case", "breakwater", "instruments.transmission.structure_x=2.5"),
     "instruments.transmission: the structure (x = 2.5) must lie between", 2),
    (("case", "breakwater", "instruments.clock.crest_at=9"), "instruments.clock.crest_at: x = 9", 2),
    (lambda t: ("study", "breakwater-interface", "--report", "--out", str(t / "none")),
     "study breakwater-interface: no finished run in", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[instruments.windows]]\nname = 'w'\nx_min = 0.5\nx_max = 0.4\n"
                                           "z_min = 0.0\nz_max = 0.1\n")), "window w: the box x[0.5, 0.4] z[0.0, 0.1] is empty", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[instruments.windows]]\nname = 'w'\nx_min = 0.5\nx_max = 1.4\n"
                                           "z_min = 0.0\nz_max = 0.1\n")), "window w: the box x[0.5, 1.4] z[0.0, 0.1] lies outside the tank", 2),
    (("case", "dam_break", "dx=-1"), "dx: must be a positive number", 2),
    (("case", "dam_break", "tank.width=2"), "tank.width: unknown key", 2),
    (("case", "no_such_case"), "unknown case 'no_such_case'", 2),
    (lambda t: ("run", str(t / "missing.toml")), "does not exist", 2),
    (lambda t: ("run", _scene_file(t, "name = 's'\ndx = [")), "malformed TOML", 2),
    (lambda t: ("run", _scene_file(t, "colour = 1\n" + TANK)), "unknown key", 2),
    (("case", "dam_break", "dx=abc"), "dx: must be a number, got 'abc'", 2),
    (("case", "dam_break", "t_end=0"), "t_end: must be a positive number", 2),
    (("case", "dam_break", "courant=0.9"), "courant: must be in [0.1, 0.5]", 2),
    (("case", "dam_break", "h_factor=3"), "h_factor: must be in [1.0, 1.8]", 2),
    (("case", "dam_break", "kernel=gauss"), "kernel: must be one of", 2),
    (("case", "dam_break", "scheme=fast"), "scheme: unknown scheme 'fast'", 2),
    (("case", "still_water", "solver.noise_damping=1"), "solver.noise_damping: scheme 'gui2015' does not use it", 2),
    (("case", "dam_break", "physics.gravity=-1"), "physics.gravity: must be >= 0", 2),
    (("case", "dam_break", "tank.periodic=maybe"), "tank.periodic: must be true or false", 2),
    (("case", "dam_break", "foo.bar=1"), "foo.bar: unknown key (no section 'foo')", 2),
    (("case", "dam_break", "dx"), "override 'dx': expected key=value", 2),
    (("case", "dam_break", "dx=0.0333"), "tank.length: 0.584 is not a whole number of dx", 2),
    (lambda t: ("run", _scene_file(t, TANK + "[[fluid]]\nx_min = 0.5\nx_max = 1.5\nz_min = 0.0\nz_max = 0.3\n")),
     "fluid[0]: block x[0.5, 1.5] z[0.0, 0.3] lies outside the tank", 2),
    (lambda t: ("run", _scene_file(t, "water_level = 0.9\n" + TANK)), "water_level: 0.9 must lie above", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[blocks]]\npoints = [[0.1, 0.0], [0.2, 0.0]]\n")),
     "points must be three or more", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[porous.zones]]\nx_min = 0.1\nx_max = 0.3\nz_min = 0.0\n"
                                           "z_max = 0.2\nporosity = 1.5\nd50 = 0.01\n")), "porosity must be in (0, 1)", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[porous.zones]]\nx_min = 0.5\nx_max = 1.5\nz_min = 0.0\n"
                                           "z_max = 0.2\nporosity = 0.4\nd50 = 0.01\n")), "porous.zones[0]: the region", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[porous.zones]]\nx_min = 0.1\nx_max = 0.3\nz_min = 0.0\n"
                                           "z_max = 0.2\nporosity = 0.4\nd50 = 0.01\n[[porous.zones]]\nx_min = 0.2\n"
                                           "x_max = 0.4\nz_min = 0.0\nz_max = 0.2\nporosity = 0.4\nd50 = 0.01\n")),
     "porous.zones[1]: overlaps porous.zones[0]", 2),
    (lambda t: ("run", _scene_file(t, WATER + "[[porous.zones]]\nx_min = 0.1\nx_max = 0.3\nz_min = 0.0\n"
                                           "z_max = 0.2\nporosity = 0.2\npermeability = 1e-11\nforchheimer = 0.5\n")),
     "set dt_max <=", 2),
    (("case", "solitary_flat", "wave_maker.amplitude=0.1"), "wave_maker.amplitude: A/d = 1", 2),
    (("case", "solitary_flat", "damping.length=10"), "damping.length: 10.0 must be shorter than the tank", 2),
    (("case", "solitary_flat", 'instruments.gauges=[{name = "g", x = 9.0}]'), "gauge g: x = 9.0 lies outside", 2),
    (("case", "dam_break", "--frobnicate"), "unrecognized arguments: --frobnicate", 2),
    (("cases",), "invalid choice: 'cases'", 2),
    (lambda t: ("case", *DB[1:], "--restart", str(t)), "no checkpoint.h5 there", 2),
    (lambda t: (*DB, "--out", str((t / "file").write_text("x") and t / "file")), "a file of that name is in the way", 2),
    (lambda t: (*DB, "--out", str(t / "file" / "out")) if (t / "file").write_text("x") else (),
     "cannot be made", 2),
    (("case", "still_water", "dx=0.02", "solver.ksp_max_it=2", "solver.ksp_rtol=1e-12", "--quiet"),
     "pressure Poisson solve did not converge", 1),
]


@pytest.mark.parametrize("args,expected,code", CASES, ids=[f"{k:02d}" for k in range(len(CASES))])
def test_broken_input_is_one_line_naming_the_cause(tmp_path, capsys, args, expected, code, monkeypatch):
    monkeypatch.chdir(tmp_path)  # default output folders land here
    args = args(tmp_path) if callable(args) else args
    if "--out" not in args and "--restart" not in args and args[0] in ("case", "run"):
        args = (*args, "--out", str(tmp_path / "out"))
    assert main(list(args)) == code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip() and "] INFO " not in line and "] WARNING " not in line]
    assert len(lines) == 1 and expected in lines[0], err
    assert "Traceback" not in err


def test_there_are_thirty_of_them():
    assert len(CASES) >= 30
