"""A wall that lets go (issue): fluid falling along a vertical no-slip wall is not held by it."""
import numpy as np
import pytest

import pisph
from pisph.scene import FluidBlock, Scene, Tank


def falling_layer(scheme: str) -> Scene:
    """A layer 0.05 m wide and 0.1 m tall against the left wall, its foot 0.3 m above the floor: in 0.18 s it
    falls 0.16 m, so it meets nothing but the wall (10 x 20 particles)."""
    return Scene(name="falling_layer", dx=0.005, t_end=0.18, tank=Tank(0.2, 0.5),
                 fluid=(FluidBlock(0.0, 0.05, 0.3, 0.4),), scheme=scheme)


def fall_acceleration(scene: Scene) -> float:
    """Downward acceleration of the layer's centre of mass: slope of its mean vertical velocity over
    t >= 0.03 s (the first steps start from rest, when the wall condition still sees fluid at rest)."""
    sim = pisph.Simulation(scene)
    times, speeds = [], []
    try:
        while sim.time < scene.t_end * (1 - 1e-12):
            sim.step(scene.t_end - sim.time)
            f = sim.fields()
            fluid = f["kind"] == 0
            times.append(sim.time)
            speeds.append(np.average(f["w"][fluid], weights=f["mass"][fluid]))
            assert f["x"][fluid].min() > 0.0  # nothing went into the wall
    finally:
        sim.close()
    times, speeds = np.array(times), np.array(speeds)
    late = times >= 0.03
    return -np.polyfit(times[late], speeds[late], 1)[0]


@pytest.mark.parametrize("scheme", ["pisph", "impact"])
def test_layer_falling_beside_a_wall_accelerates_at_g(scheme):
    scene = falling_layer(scheme)
    acceleration = fall_acceleration(scene)
    # The criterion: g within 1 %. What a real wall takes at nu = 1e-6 is less: the boundary layer of
    # the fall relative to the wall, U = g t, has the displacement thickness (4/3) sqrt(nu t / pi) = 0.32 mm at
    # t = 0.18 s, 0.6 % of the layer's width, and its growth as sqrt(t) takes about 0.7 % off the slope fitted
    # over 0.03-0.18 s (dx = 5 mm cannot resolve it: the computed drag is smaller). The paper's scheme holds
    # the layer back by 3.3 % (docs/validation.md#walls).
    assert acceleration == pytest.approx(scene.physics.gravity, rel=0.01)
