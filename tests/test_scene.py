"""A scene is validated once, at construction, with one-line errors that name the key."""
import numpy as np
import pytest

import pisph
from pisph import SceneError
from pisph.scene import FluidBlock, Scene, Tank


def _data(**changes):
    data = {"name": "s", "dx": 0.02, "t_end": 1.0, "tank": {"length": 1.0, "height": 0.6},
            "fluid": [{"x_min": 0.0, "x_max": 0.5, "z_min": 0.0, "z_max": 0.4}]}
    data.update(changes)
    return data


@pytest.mark.parametrize("changes,key", [
    ({"dxx": 0.1}, "dxx: unknown key"),
    ({"tank": {"length": 1.0}}, "tank.height: missing value"),
    ({"tank": {"length": -1.0, "height": 0.6}}, "tank.length: must be a positive number"),
    ({"dx": 0.0}, "dx: must be a positive number"),
    ({"h_factor": 2.0}, "h_factor: must be in [1.0, 1.8]"),
    ({"h_factor": 0.8}, "h_factor: must be in [1.0, 1.8]"),
    ({"courant": 0.05}, "courant: must be in [0.1, 0.5]"),
    ({"courant": 0.6}, "courant: must be in [0.1, 0.5]"),
    ({"kernel": "gauss"}, "kernel: must be one of"),
    ({"fluid": [{"x_min": 0.0, "x_max": 1.5, "z_min": 0.0, "z_max": 0.4}]}, "fluid[0]: block"),
    ({"fluid": [{"x_min": 0.5, "x_max": 0.2, "z_min": 0.0, "z_max": 0.4}]}, "fluid.x_max: must exceed"),
    ({"fluid": []}, "fluid: a scene needs at least one fluid block"),
    ({"scheme": "magic"}, "scheme: unknown scheme 'magic'; known schemes: pisph"),
    ({"solver": {"ppe_source": "magic"}}, "solver.ppe_source: unknown key"),
    ({"solver": {"ksp_rtol": 0.5}}, "solver.ksp_rtol: must be in"),
    ({"solver": {"ksp_max_it": 2.5}}, "solver.ksp_max_it: must be an integer"),
    ({"solver": {"amg_reuse": True}}, "solver.amg_reuse: must be an integer"),
    ({"scheme": "gui2015", "solver": {"noise_damping": 1.0}}, "solver.noise_damping: scheme 'gui2015' does not use it"),
    ({"scheme": "impact", "solver": {"shifting_coefficient": 1.0}}, "solver.shifting_coefficient: scheme 'impact'"),
    ({"scheme": "gui2015", "solver": {"correction_rtol": 1e-3}}, "solver.correction_rtol: scheme 'gui2015' does not"),
    ({"scheme": "impact", "solver": {"correction_rtol": 0.5}}, "solver.correction_rtol: must be in"),
    ({"scheme": "gui2015", "solver": {"correction_max_it": 2}}, "solver.correction_max_it: scheme 'gui2015' does not"),
    ({"scheme": "impact", "solver": {"correction_max_it": 0}}, "solver.correction_max_it: must be a positive integer"),
    ({"scheme": "impact", "solver": {"noise_filter": 0.1}}, "solver.noise_filter: scheme 'impact' does not use it"),
    ({"scheme": "pisph", "solver": {"noise_filter": 0.9}}, "solver.noise_filter: must be in [0.0, 0.5]"),
    ({"scheme": "gui2015", "solver": {"skin_correction": 0.5}},
     "solver.skin_correction: scheme 'gui2015' does not use it"),
    ({"scheme": "pisph", "solver": {"skin_correction": 0.0}}, "solver.skin_correction: must be in (0.0, 1.0]"),
    ({"scheme": {"name": "mine", "ppe_source": "divergence_free"}}, "scheme.laplacian: missing value"),
    ({"t_end": "long"}, "t_end: must be a number"),
])
def test_bad_scene_is_refused_naming_the_key(changes, key):
    with pytest.raises(SceneError) as info:
        Scene.from_dict(_data(**changes))
    message = str(info.value)
    assert key in message
    assert "\n" not in message


def test_python_and_dict_construction_agree():
    from_python = Scene(name="s", dx=0.02, t_end=1.0, tank=Tank(1.0, 0.6), fluid=(FluidBlock(0.0, 0.5, 0.0, 0.4),))
    assert Scene.from_dict(_data()) == from_python
    assert from_python.h == pytest.approx(0.026)


def test_overrides_replace_dotted_keys_and_revalidate():
    scene = pisph.load_case("dam_break", t_end=0.25, **{"solver.ksp_rtol": 1e-6})
    assert scene.t_end == 0.25 and scene.solver.ksp_rtol == 1e-6
    with pytest.raises(SceneError, match="solver.nope: unknown key"):
        scene.with_overrides({"solver.nope": 1})
    with pytest.raises(SceneError, match="dx: must be a positive number"):
        scene.with_overrides({"dx": -0.01})


def test_toml_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("dx = [1,\n")
    with pytest.raises(SceneError, match="malformed TOML"):
        Scene.from_toml(bad)
    with pytest.raises(SceneError, match="does not exist"):
        Scene.from_toml(tmp_path / "missing.toml")


def test_registered_cases_load():
    assert {"still_water", "dam_break"} <= set(pisph.list_cases())
    for name in pisph.list_cases():
        assert pisph.load_case(name).name == name
    with pytest.raises(SceneError, match="unknown case"):
        pisph.load_case("no_such_case")


@pytest.mark.parametrize("name", pisph.list_cases())
def test_every_registered_case_runs_a_few_steps(name):
    sim = pisph.Simulation(pisph.load_case(name))
    for _ in range(3):
        sim.step(sim.scene.t_end)
    d = sim.diagnostics()
    # three steps from the initial state: nothing moves faster than free fall from the tank's top could
    # make it, no particle is lost, none is past a wall line
    assert np.isfinite(d["max_speed"]) and d["max_speed"] < (2.0 * 9.81 * sim.scene.tank.height) ** 0.5
    assert d["n_fluid"] == sim.initial_diagnostics["n_fluid"]
    assert d["wall_penetration"] < 0.5 * sim.scene.dx
    sim.close()
