"""Wang et al. pair potential: well depth −ε, force = −dΦ/dr, Taichi = numpy."""
import numpy as np
import pytest

from sph import pair_potential as pp


def test_well_depth_is_minus_epsilon_at_r_min():
    sigma, eps = 1.0, 2.5
    r = np.linspace(1.0, 2.5, 20001)
    phi = pp.potential(r, eps, sigma)
    assert phi.min() == pytest.approx(-eps, rel=1e-9)
    outside = r > pp.well_position(sigma) + 1e-3
    assert np.all(phi[outside] > -eps)  # the minimum of Eq. 4.1 is at r_min...
    assert np.all(phi[r < pp.well_position(sigma)] == pytest.approx(-eps))  # ...the core is flat
    assert pp.potential(2.5, eps, sigma) == pytest.approx(0.0, abs=1e-12)


def test_force_is_minus_gradient_and_attractive():
    sigma, eps = 1.3, 0.7
    r = np.linspace(pp.well_position(sigma) + 1e-3, 2.5 * sigma - 1e-3, 40)
    d = 1e-7
    dphi = (pp.potential(r + d, eps, sigma) - pp.potential(r - d, eps, sigma)) / (2 * d)
    np.testing.assert_allclose(pp.force_factor(r, eps, sigma) * r, -dphi, rtol=1e-5, atol=1e-9)
    assert np.all(pp.force_factor(r, eps, sigma) <= 0)
    # flat core: no force inside r_min
    assert np.all(pp.force_factor(np.linspace(0.1, 1.17, 10) * sigma, eps, sigma) == 0)


def test_taichi_force_factor_matches_numpy(ti_cpu):
    ti = ti_cpu
    pot = pp.WangPotential(sigma=1.3)
    r = np.linspace(0.3, 3.4, 64)
    out = ti.field(float, r.size)

    @ti.kernel
    def evaluate(rs: ti.types.ndarray()):
        for k in range(r.size):
            out[k] = pot.force_factor(rs[k] * rs[k], 0.7)

    evaluate(r)
    np.testing.assert_allclose(out.to_numpy(), pp.force_factor(r, 0.7, 1.3), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("dim, value", [(2, -9.007), (3, -25.50)])
def test_cohesive_pressure_of_the_lattice(dim, value):
    # at h = 1.8 ds the pair force reaches 2h = 3.6 ds, σ = 1.44 ds
    assert pp.cohesive_pressure(1.0, 1.44, 1.0, dim) == pytest.approx(value, rel=1e-3)


@pytest.mark.parametrize("with_walls", [False, True])
def test_solver_pairs_fluid_with_fluid_only(ti_cpu, with_walls):
    """The solver's ε of a (fluid, type) pair: ε for fluid, 0 for walls, with or without walls
    in the scene (one type: a constant; several: a select on the neighbour's type)."""
    ti = ti_cpu
    from sph.particles import ParticleSet, ParticleType, lattice, make_particles
    from sph.solver import Solver, SolverConfig

    ds = 1e-5
    parts = [make_particles(lattice((0, 0), (4 * ds, 4 * ds), ds), ParticleType.FLUID, 1e-7)]
    if with_walls:
        parts.append(make_particles(lattice((0, -2 * ds), (4 * ds, 0), ds), ParticleType.WALL, 1e-7))
    box = (-ds, -3 * ds), (5 * ds, 5 * ds)
    cfg = SolverConfig(dim=2, spacing=ds, rho0=1000.0, mu=1e-3, c0=1.0, gravity=(0.0, 0.0),
                       lower=box[0], upper=box[1], periodic=(False, False), region_lower=box[0],
                       region_upper=box[1], epsilon=2e-9, sigma=1.8 * ds * 2 / 2.5)
    s = Solver(ParticleSet.concatenate(*parts), cfg)
    out = ti.field(float, 2)

    @ti.kernel
    def evaluate():
        for k in range(2):
            out[k] = s._epsilon(k)

    evaluate()
    assert out[0] == 2e-9
    if with_walls:  # (without, no neighbour is a wall and the type is not looked at)
        assert out[1] == 0.0
