"""Square droplet relaxing to a circle under the pair potential (thesis §4.3.1, Fig. 4.3), small.

Checks: the polar moment of inertia falls from the square's (π/3 = 1.047 times a disc's of the
same area) to within 1 % of the disc's; after its peak the kinetic energy falls by four orders
of magnitude; the Laplace estimate γ = R ΔP is positive and finite.

Not asserted, because it does not hold: a strictly monotonic decay (thesis Fig. 4.3). After
the first collapse the kinetic energy shows bursts of up to 1e-2 of its peak (window means
1.6e-10 → 3.2e-8 J/m even at μ = 0.05 Pa·s), when the particle packing rearranges at once: a
pair potential at the particle scale makes the droplet a soft solid with a small yield stress
(see sph.pair_potential and the report of pipelines/sph_surface_tension.py).
The calibration against a target γ is in pipelines/sph_surface_tension.py.
"""
import math

import numpy as np

from sph.case import parse_case
from sph.particles import ParticleType
from sph.simulation import Simulation

from sph_cases import example_case


def roundness(x, mass, area):
    """Polar moment of inertia over that of a disc of the same area (1 for a disc)."""
    c = np.average(x, axis=0, weights=mass)
    j = np.sum(mass * np.sum((x - c) ** 2, axis=1))
    return j / (mass.sum() * area / (2 * math.pi))


def test_square_becomes_a_circle_and_comes_to_rest():
    case = parse_case(example_case("droplet2d.toml", end_time=1.5e-3,
                                   droplet={"shape": "box", "size": 2.4e-4}))
    sim = Simulation(case)
    solver = sim.solver
    area = solver.n_fluid * sim.scene.mass / case.fluid.density
    start = solver.f.to_numpy("x", "mass")
    assert roundness(start["x"], start["mass"], area) > 1.04  # a 12 × 12 lattice square
    solver.initialise()
    rows = []
    while solver.t < case.end_time:
        solver.step()
        if solver.steps % 10 == 0:
            rows.append(sim.sample())
    end = solver.f.to_numpy("x", "mass", "kind")
    fluid = end["kind"] == ParticleType.FLUID
    assert roundness(end["x"][fluid], end["mass"][fluid], area) < 1.01
    ke = np.array([r["kinetic_energy_J"] for r in rows])
    after = ke[np.argmax(ke):]
    windows = np.array([w.mean() for w in np.array_split(after, 8)])
    assert windows[-1] < 1e-4 * windows[0]
    assert np.all(windows[1:] < 0.1 * windows[0])
    gamma = np.array([r["surface_tension_N_per_m"] for r in rows[-20:]])
    assert np.all(np.isfinite(gamma)) and gamma.mean() > 0
