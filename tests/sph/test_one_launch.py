"""The one-launch step (sph.solver) against the stage-by-stage step: the same trajectory, and
neighbour lists that never go stale inside a launch."""
import numpy as np
import pytest
from sph_cases import example_case

from sph.case import parse_case
from sph.simulation import Simulation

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
    assert s.one_launch  # no hooks, no CSF: these scenes qualify
    s.one_launch = one_launch
    half_skin2 = s.grid.half_skin2
    for _ in range(steps):
        in_one = s.one_launch and not s._lists_may_go_stale
        s.step()
        if in_one:  # the launch used the lists it started with: they must still be valid
            assert s.integrator.moved2() < half_skin2
    return s, s.f.to_numpy("x", "v")


@pytest.mark.parametrize("data, steps, rebuilds", [(DROPLET, 150, True), (CSF_DROPLET, 150, True),
                                                   (HYDROSTATIC, 60, False)],
                         ids=["droplet (lists rebuilt)", "CSF droplet (normals, net force)",
                              "hydrostatic (wall BC in the launch)"])
def test_one_launch_step_matches_the_staged_step(data, steps, rebuilds):
    fused, a = _run(data, steps, True)
    staged, b = _run(data, steps, False)
    assert staged.one_launch_steps == 0
    assert fused.one_launch_steps > 0.5 * steps
    assert fused.grid.builds == staged.grid.builds
    if rebuilds:  # the bound sent some steps through the staged path
        assert fused.grid.builds > 1 and fused.one_launch_steps < steps
    for name in ("x", "v"):
        np.testing.assert_allclose(a[name], b[name], rtol=1e-12, atol=1e-15 * np.abs(b[name]).max())
    assert fused.t == pytest.approx(staged.t, rel=1e-12)


def test_hooks_attached_after_initialise_are_refused():
    sim = Simulation(parse_case(DROPLET))
    s = sim.solver
    s.initialise()
    s.hooks.append(lambda solver: None)
    with pytest.raises(RuntimeError, match="before initialise"):
        s.step()
