"""Mode-2 oscillation of a 2D water drop under the calibrated CSF (R/ds = 15): the period of
the deformation D(t) against Lamb's T = 2π sqrt(ρR³/(6γ)) within 5 %, and its decay time
against R²/(4ν) within 30 % (the truncated kernel at the free surface dissipates less: the
pipeline measures +20 %)."""
import math

import numpy as np
from scipy.optimize import curve_fit

from sph.case import parse_case
from sph.simulation import Simulation

from sph_cases import example_case


def test_csf_mode2_period_and_decay():
    rho, gamma, mu = 998.0, 0.0728, 5e-3
    radius0 = 3e-4
    period = 2 * math.pi * math.sqrt(rho * radius0**3 / (6 * gamma))
    sim = Simulation(parse_case(example_case("oscillation2d.toml", end_time=3 * period,
                                             fluid__viscosity=mu)))
    solver = sim.solver
    solver.initialise()
    t, d = [], []
    while solver.t < sim.case.end_time:
        solver.step()
        if solver.steps % 5 == 0:
            row = sim.sample()
            t.append(row["time_s"])
            d.append(row["deformation"])
    t, d = np.array(t), np.array(d)

    def model(t, off, a, tau, omega, phi):
        return off + a * np.exp(-t / tau) * np.cos(omega * t + phi)

    (off, a, tau, omega, phi), _ = curve_fit(model, t, d, p0=(0.0, d[0], period, 2 * math.pi / period, 0.0),
                                             maxfev=20000)
    radius = sim.scene.radius
    theory = 2 * math.pi * math.sqrt(rho * radius**3 / (6 * gamma))
    assert abs(2 * math.pi / abs(omega) / theory - 1) < 0.05
    assert abs(tau / (radius**2 / (4 * mu / rho)) - 1) < 0.3
