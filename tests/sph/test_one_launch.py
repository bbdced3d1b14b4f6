"""The one-launch step (sph.solver) against the stage-by-stage step, and several steps per launch
against one: the same trajectory, and neighbour lists that never go stale inside a launch."""
import math

import numpy as np
import pytest
from sph_cases import example_case

from sph.case import parse_case
from sph.particles import ParticleType
from sph.simulation import Simulation
from sph.solver import SolverError

DROPLET = {"scene": "droplet", "dimension": 2, "spacing": 2e-5, "end_time": 1.0,
           "fluid": {"density": 998.0, "viscosity": 1e-3, "surface_tension": 0.0728},
           "output": {"snapshot_interval": 1.0}, "droplet": {"shape": "box", "size": 20 * 2e-5},
           "solver": {"h_ratio": 1.3, "surface_force": "pair_potential"}}
CSF_DROPLET = {**DROPLET, "fluid": {**DROPLET["fluid"], "viscosity": 0.05},
               "solver": {"surface_force": "csf"}}
HYDROSTATIC = example_case("hydrostatic2d.toml", hydrostatic__height=5e-4, hydrostatic__width=5e-4)


def _run(data, steps, one_launch):
    sim = Simulation(parse_case(data))
    s = sim.solver
    s.initialise()
    assert s.one_launch  # no hooks, no separate viscosity pass: these scenes qualify
    s.one_launch = one_launch
    for _ in range(steps):
        s.step()
    return s, s.f.to_numpy("x", "v")


def _assert_same_state(a, b):
    for name in ("x", "v"):
        np.testing.assert_allclose(a[name], b[name], rtol=1e-12, atol=1e-15 * np.abs(b[name]).max())


@pytest.mark.parametrize("data, steps, rebuilds", [(DROPLET, 150, True), (CSF_DROPLET, 150, True),
                                                   (HYDROSTATIC, 60, False)],
                         ids=["droplet (lists rebuilt)", "CSF droplet (normals, net force)",
                              "hydrostatic (wall BC in the launch)"])
def test_one_launch_step_matches_the_staged_step(data, steps, rebuilds):
    fused, a = _run(data, steps, True)
    staged, b = _run(data, steps, False)
    assert staged.launches == 0
    # rebuilt after the same drifts: the launch stopped at each drift that made the lists stale
    assert fused.grid.builds == staged.grid.builds
    # one launch a step, and one more to finish each step whose drift made the lists stale
    # (the first build is the initialisation's)
    assert fused.launches == steps + fused.grid.builds - 1
    if rebuilds:
        assert fused.grid.builds > 1
    _assert_same_state(a, b)
    assert fused.t == pytest.approx(staged.t, rel=1e-12)


@pytest.mark.parametrize("data, steps", [(DROPLET, 150), (CSF_DROPLET, 150), (HYDROSTATIC, 60)],
                         ids=["droplet", "CSF droplet", "hydrostatic"])
def test_launches_of_several_steps_match_single_steps(data, steps):
    single, a = _run(data, steps, True)
    sim = Simulation(parse_case(data))
    s = sim.solver
    s.initialise()
    while s.t < single.t:  # advance stops at the first step that reaches single.t: the same one
        s.advance(single.t)
    assert s.steps == single.steps and s.t == single.t
    assert s.grid.builds == single.grid.builds
    assert s.launches < 0.5 * steps  # most launches took several steps
    _assert_same_state(s.f.to_numpy("x", "v"), a)


@pytest.mark.parametrize("one_launch", [True, False], ids=["launch of several steps", "staged"])
def test_a_particle_thrown_through_the_floor_stops_the_run_at_that_step(one_launch):
    sim = Simulation(parse_case(HYDROSTATIC))
    s = sim.solver
    s.initialise()
    s.one_launch = one_launch
    for _ in range(5):
        s.step()
    a = s.f.to_numpy("x", "v", "kind")
    fluid = np.flatnonzero(a["kind"] == ParticleType.FLUID)
    low = fluid[np.argmin(a["x"][fluid, 1])]
    v = s.f.v.to_numpy()  # in the fields' order
    slot = int(np.flatnonzero(s.f.pid.to_numpy() == low)[0])
    v[slot, 1] = -2.0 * a["x"][low, 1] / s.dt  # past the floor and its wall particles in one drift
    s.f.v.from_numpy(v)
    with pytest.raises(SolverError, match=r"1 fluid particle\(s\) left the fluid region .*\(step 6\)"):
        s.advance(math.inf)
    assert s.steps == 6


def test_hooks_attached_after_initialise_are_refused():
    sim = Simulation(parse_case(DROPLET))
    s = sim.solver
    s.initialise()
    s.hooks.append(lambda solver: None)
    with pytest.raises(RuntimeError, match="before initialise"):
        s.step()
