"""Tait equation of state (thesis Eq. 2.65 / 3.3, PHYSICS.md SPH section).

    p = B [(ρ/ρ0)⁷ − 1] + p_b,   B = c0² ρ0 / 7,

with c0 an artificial speed of sound: c0 ≥ 10 v_max and ρ0 c0² ≫ the pressures of the scene
keep |Δρ/ρ0| ≲ 1 % (weak compressibility; PySPH's ``TaitEOS`` notes the same rule).

``p_min`` is a lower bound. A free surface computed with summation density has a density
deficit in the outer ~2h (truncated kernel support), which Tait turns into a spurious tension
of order B·Δρ/ρ0, far above any physical surface tension at these scales. Free-surface scenes
therefore set ``p_min = 0``: the ambient pressure is zero and cohesion comes only from the pair
potential. Confined scenes leave ``p_min = -inf``.

Internal energy per unit mass, with de/dρ = p/ρ² (used by the energy check):

    e(ρ) = (B/ρ0) [ (ρ/ρ0)⁶/6 + ρ0/ρ − 7/6 ] + p_b (1/ρ0 − 1/ρ)   (unclamped branch).
"""

import math

import numpy as np
import taichi as ti

GAMMA = 7.0


@ti.data_oriented
class TaitEOS:
    """Tait EOS with reference density ``rho0`` [kg/m³], sound speed ``c0`` [m/s],
    background pressure ``p_background`` [Pa] and lower bound ``p_min`` [Pa]."""

    def __init__(self, rho0: float, c0: float, p_background: float = 0.0,
                 p_min: float = -math.inf):
        self.rho0 = float(rho0)
        self.c0 = float(c0)
        self.B = self.c0**2 * self.rho0 / GAMMA
        self.p_background = float(p_background)
        self.p_min = float(p_min) if math.isfinite(p_min) else -1e300

    def pressure_np(self, rho):
        p = self.B * ((np.asarray(rho) / self.rho0) ** GAMMA - 1.0) + self.p_background
        return np.maximum(p, self.p_min)

    def internal_energy_np(self, rho):
        """e(ρ) [J/kg] of the unclamped EOS, zero at ρ0."""
        s = np.asarray(rho) / self.rho0
        return (self.B / self.rho0) * (s**6 / 6.0 + 1.0 / s - 7.0 / 6.0) \
            + self.p_background * (1.0 / self.rho0 - 1.0 / np.asarray(rho))

    @ti.func
    def pressure(self, rho):
        s = rho / self.rho0
        s2 = s * s
        s7 = s2 * s2 * s2 * s
        return ti.max(self.B * (s7 - 1.0) + self.p_background, self.p_min)

    @ti.func
    def density(self, p):
        """Inverse EOS ρ(p), used for wall particles (Adami et al. 2012)."""
        x = ti.max((p - self.p_background) / self.B + 1.0, 1e-6)
        return self.rho0 * ti.pow(x, 1.0 / GAMMA)
