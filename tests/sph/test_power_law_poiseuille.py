"""Steady plane Poiseuille flow of a power-law liquid (the viscosity model of the channel
scene, sph.viscosity.PowerLaw) against the exact profile

    u(y) = n/(n+1) (G/K)^(1/n) (H^(1+1/n) − |y − H|^(1+1/n)),   H = d/2, G = ρ F,

at the two ends of the shear-rate range of the shipped power-law channel case (γ̇_w ≈ 430 and
93 1/s; K = 0.1 Pa·s^n, n = 0.6, d = 300 µm, 15 particles across, γ̇ clipped at 25 1/s).
Measured (harmonic-mean pair viscosity, sph.viscosity): mean velocity 3.1 % and 1.3 % low.
"""
import math

import pytest

from sph.case import parse_case
from sph.particles import ParticleType
from sph.simulation import Simulation
from sph.viscosity import PowerLaw

K, N, RHO, GAP, DS = 0.1, 0.6, 1000.0, 300e-6, 20e-6


def _mean_velocity(body_force: float) -> tuple[float, float]:
    """(SPH, exact) mean velocity [m/s] after 8 ms (≈ 3 viscous times: steady)."""
    half = GAP / 2
    g = RHO * body_force
    exact = N / (2 * N + 1) * (g / K) ** (1 / N) * half ** (1 + 1 / N)
    wall_rate = (g * half / K) ** (1 / N)
    data = {"scene": "poiseuille", "dimension": 2, "spacing": DS, "end_time": 8e-3,
            "fluid": {"density": RHO, "viscosity": K * wall_rate ** (N - 1), "sound_speed": 20 * exact},
            "output": {"snapshot_interval": 1.0}, "poiseuille": {"gap": GAP, "body_force": body_force}}
    sim = Simulation(parse_case(data))
    s = sim.solver
    s.viscosity = PowerLaw(s.f, s.grid, s.kernel, K, N, 25.0, 1e5, DS)
    s.initialise()
    while s.t < sim.case.end_time:
        s.step()
    a = s.f.to_numpy("v", "kind")
    return float(a["v"][a["kind"] == ParticleType.FLUID, 0].mean()), exact


def test_power_law_channel_flow_and_its_flow_index():
    forces = (25.2, 10.1)  # τ_w = ρ F H = 3.78 and 1.52 Pa
    (u_hi, exact_hi), (u_lo, exact_lo) = (_mean_velocity(f) for f in forces)
    assert u_hi == pytest.approx(exact_hi, rel=0.05)
    assert u_lo == pytest.approx(exact_lo, rel=0.03)
    # n from the two flows: τ_w ∝ F, the wall shear rate ∝ U
    n_apparent = math.log(forces[0] / forces[1]) / math.log(u_hi / u_lo)
    assert n_apparent == pytest.approx(N, abs=0.03)
