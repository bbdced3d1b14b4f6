"""Pressure inlet of the channel scene: a buffer of fluid upstream of the channel inlet
(x < 0) driven by a body force that integrates to the inlet pressure.

The buffer has the channel's cross-section and free-slip walls (no viscous drop in it);
its back face (x = x_back < 0) is a free surface at zero gauge pressure. Every step,

    p_in = ΔP + p_c − ΔP_tube(U),     U = Σ_buffer m v_x / Σ_buffer m,

with ΔP_tube the tube's lumped drop (frontrheo.theory.pressure_drops, Q = w b U) and p_c
the capillary pressure of the meniscus, which the scene does not resolve (no surface
tension or wetting is simulated). Each buffer particle gets the acceleration

    a_in = p_in A / M_buf     (A = b in 2D, per unit depth; b w in 3D; M_buf = Σ_buffer m),

so the total body force on the buffer is p_in A: the buffer's momentum balance gives
p(x = 0) = p_in − (M_buf/A) dU/dt. The buffer is a device, and its inertia is not the
experiment's (a pressure reservoir has none): the body force also supplies it, a_in +=
a_ff, with a_ff the column's quasi-steady acceleration at its current length (``feedforward``,
from the lumped model in the channel scene), which leaves p(0) = p_in − (M_buf/A)(dU/dt −
a_ff), a residue of second order. A feedback on the measured dU/dt instead makes the buffer
ring where nothing damps it (no tube): in a decelerating shear-thinning run, ±50 % swings
of U and a flow 5–15 % faster than with the feedforward. The walls exert no axial force on the buffer (free
slip, pressure normal to the walls), so nothing else enters. This replaces the thesis'
reservoir with a height-dependent body force (Eq. 5.2, f_h), which hid the imposed pressure:
here ΔP in the case file is the experiment's ΔP.

The buffer holds all the liquid the run will push into the channel (its length is the
filled length plus a margin), so it never runs dry and no particle is created. The
pressure at x = 0 is probed as the mean SPH pressure of the fluid particles within one
spacing of the inlet plane, and reported next to p_in in the diagnostics.
"""

import math

import taichi as ti

from .fields import read_small
from .particles import ParticleType

# measure slots: 0 Σm (buffer), 1 Σ m v_x (buffer), 2 min x (fluid), 3 Σ p (probe),
# 4 n (probe), 5 n fluid outside the channel walls' cross-section
_SLOTS = 6


@ti.data_oriented
class PressureInlet:
    """Body-force pressure inlet on the fluid at x < 0 of ``fields``.

    drive : ΔP + p_c [Pa];  tube_drop(U) : the tube's lumped pressure drop [Pa] at column
    velocity U [m/s];  area : A [m, or m² in 3D];  spacing : ds [m] (probe half-width);
    feedforward(M_buf) : the acceleration [m/s²] the buffer's inertia is compensated with,
    given the buffer mass (None: none)
    """

    def __init__(self, fields, drive: float, tube_drop, area: float, spacing: float,
                 feedforward=None):
        self.f = fields
        self.feedforward = feedforward
        self.drive = float(drive)
        self.tube_drop = tube_drop
        self.area = float(area)
        self.spacing = float(spacing)
        self.out = ti.field(float, _SLOTS)
        self.a_in = 0.0
        self.p_in = self.drive
        self.u = 0.0
        self.mass = 0.0
        self.x_back = 0.0
        self.p_probe = math.nan

    @ti.kernel
    def _measure(self):
        ti.loop_config(serialize=self.f.serial)
        for k in range(_SLOTS):
            self.out[k] = 0.0
        self.out[2] = 1e300
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                x = self.f.x[i][0]
                if x < 0.0:
                    m = self.f.mass[i]
                    self.out[0] += m
                    self.out[1] += m * self.f.v[i][0]
                ti.atomic_min(self.out[2], x)
                if ti.abs(x) < self.spacing:
                    self.out[3] += self.f.p[i]
                    self.out[4] += 1.0

    @ti.kernel
    def _push(self, a_in: float):
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID and self.f.x[i][0] < 0.0:
                self.f.a[i][0] += a_in

    @ti.kernel
    def free_slip(self):
        """Free slip on the buffer walls: the no-slip ghost velocity −β v̂ (sph.walls, fixed
        walls) gets its axial component replaced by +v̂_x."""
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.WALL and self.f.x[i][0] < 0.0:
                self.f.v_seen[i][0] = -self.f.v_seen[i][0] / self.f.ghost_factor[i]

    @ti.kernel
    def bulk_tension(self, eos: ti.template(), threshold: float):
        """Unclamped Tait pressure (tension allowed) for bulk fluid particles, surface
        indicator below ``threshold``: the free-surface clamp p ≥ 0 (sph.eos) is for the
        kernel-truncation deficit at a surface, not for liquid that is being stretched."""
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID and self.f.surface[i] < threshold:
                rho = self.f.rho[i]
                if rho < eos.rho0:
                    p = eos.tension_pressure(rho)
                    self.f.p[i] = p
                    self.f.p_rho2[i] = p / (rho * rho)

    def measure(self) -> None:
        self._measure()
        out = read_small(self.out)
        self.mass = float(out[0])
        self.u = float(out[1] / out[0]) if out[0] > 0 else 0.0
        self.x_back = float(out[2])
        self.p_probe = float(out[3] / out[4]) if out[4] > 0 else math.nan
        self.p_in = self.drive - self.tube_drop(self.u)

    def push(self) -> None:
        """Measure, then add a_in to the buffer particles (after the solver's forces)."""
        self.measure()
        if self.mass <= 0:
            raise RuntimeError("the inlet buffer ran dry")
        a_ff = self.feedforward(self.mass) if self.feedforward is not None else 0.0
        self.a_in = self.p_in * self.area / self.mass + a_ff
        self._push(self.a_in)
