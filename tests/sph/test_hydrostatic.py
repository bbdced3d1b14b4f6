"""Hydrostatic column in a tank of wall particles (Adami et al. 2012 BC), small, 2D.

Checks: the bin-averaged pressure follows ρ g (H − z) within 2 % of ρ g H below the
kernel-truncated top layer (2h), the bulk density error stays ≤ 1 %, no fluid particle crosses
a wall, and the kinetic energy of the start-up transient decays.
"""
import numpy as np
import pytest

from sph.case import parse_case
from sph.particles import ParticleType
from sph.simulation import Simulation
from sph.validation.hydrostatic import pressure_profile_error

from sph_cases import example_case


@pytest.mark.slow
def test_column_at_rest():
    case = parse_case(example_case("hydrostatic2d.toml", spacing=5e-5, end_time=0.02))
    sim = Simulation(case)
    sim.solver.initialise()
    rows = []
    while sim.solver.t < case.end_time:
        sim.solver.step()  # raises SolverError on a leak through a wall
        if sim.solver.steps % 20 == 0:
            rows.append(sim.sample())
    a = sim.solver.f.to_numpy("x", "p", "kind")
    fluid = a["kind"] == ParticleType.FLUID
    p = case.scene_params
    rho_g = case.fluid.density * p.gravity
    err, _, _ = pressure_profile_error(a["x"][fluid], a["p"][fluid], p.height, rho_g, case.spacing,
                                       sim.solver.config.h)
    assert err < 0.02, err
    assert rows[-1]["density_error_max"] < 0.01
    ke = np.array([r["kinetic_energy_J"] for r in rows])
    assert ke[-1] < 0.05 * ke.max()
    x = a["x"][fluid]
    assert np.all((x[:, 0] > 0) & (x[:, 0] < p.width) & (x[:, 1] > 0))


def _short_kernel_column(**solver):
    """The 2D column, H/ds = 20, at h = 1.3 ds to rest: its pressure slope over ρ g below the
    top 2h, its profile error (of ρ g H) and the lattice normalisation C."""
    from sph.viscosity import gradient_correction

    case = parse_case(example_case("hydrostatic2d.toml", spacing=5e-5, end_time=0.05,
                                   solver={"h_ratio": 1.3, **solver}))
    sim = Simulation(case)
    sim.solver.initialise()
    while sim.solver.t < case.end_time:
        sim.solver.step()
    a = sim.solver.f.to_numpy("x", "p", "kind")
    fluid = a["kind"] == ParticleType.FLUID
    p, h = case.scene_params, sim.solver.config.h
    rho_g = case.fluid.density * p.gravity
    z, pr = a["x"][fluid, 1], a["p"][fluid]
    below = z < p.height - 2 * h
    ratio = -np.polyfit(z[below], pr[below], 1)[0] / rho_g
    err, _, _ = pressure_profile_error(a["x"][fluid], pr, p.height, rho_g, case.spacing, h)
    return ratio, err, gradient_correction(case.spacing, h, 2)


@pytest.mark.slow
def test_short_smoothing_length_steepens_the_column_by_the_gradient_normalisation():
    """Where the fast setting fails: at h = 1.3 ds the symmetric pressure gradient sums to
    1/C of the exact gradient on the particle lattice (C = 1.0375 in 2D, sph.viscosity
    .gradient_correction; 1.0068 at h = 1.8 ds), so the column at rest carries a pressure
    gradient C ρ g — 3.7 % too steep, beyond the 2 % profile target at any resolution."""
    ratio, err, correction = _short_kernel_column()
    assert abs(ratio - correction) < 0.01, (ratio, correction)  # measured 1.0325 vs 1.0375
    assert err > 0.02


@pytest.mark.slow
def test_the_gradient_correction_makes_the_short_smoothing_length_column_exact():
    """The same column with ``[solver] gradient_correction``: the pressure gradient scaled by C
    rests at ρ g (measured slope 1.0325 ρ g without it), and the profile is within the 2 %
    target (0.38 % at H/ds = 20 in pipelines/sph_smoothing_length.py, against 3.3 % without)."""
    ratio, err, _ = _short_kernel_column(gradient_correction=True)
    assert abs(ratio - 1.0) < 0.01, ratio
    assert err < 0.02, err
