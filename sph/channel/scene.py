"""Pressure-driven filling of a straight rectangular microchannel (thesis chapters 5–6).

Liquid is pushed by the experiment's inlet pressure ΔP through a tube (lumped) into a
channel of height b and width w, and its front advances into air (empty space). Axes: x
along the channel (inlet at x = 0), y across the height, z across the width (3D only).

* ``sph2d`` — a vertical slice (x, y): an infinitely wide channel, so its lumped
  counterpart has f = 1 (sph.channel.lumped ``slice_=True``);
* ``sph3d`` — the full cross-section b × w, lumped counterpart with f(α).

Upstream of x = 0 a buffer of fluid with the channel's cross-section and free-slip walls
carries the pressure inlet of :mod:`sph.channel.inlet` (p_in = ΔP + p_c − ΔP_tube(Q)); downstream the
channel walls are no-slip (Adami). Walls are WALL_LAYERS of wall particles; a fluid particle
past the first layer of wall particles (half a spacing beyond the wall surface) stops the run
(sph.integrator: "leaked through a wall"). Free-surface particles at the contact line touch
the wall surface, so the surface itself would flag them.
The meniscus. With ``surface_force = "csf"`` (the default where the case gives γ and θ) the
particles carry the continuum surface force (sph.surface_force), which keeps the front's
shape: without it the free surface is drawn out into a tongue whose lead grows with time, and
the leading edge misreads the flow (R² 0.93–0.94 and η 13–15 % low against the lumped curve at
300 µm). Three choices make it hold:

* the tension the particles carry is the least that keeps the meniscus quasi-static,
  γ_p = min(γ, μ U_peak/Ca, μ²/(ρ0 ds Oh²), D b (ΔP + p_c)) with Ca = ``MENISCUS_CAPILLARY``,
  Oh = ``MENISCUS_OHNESORGE`` and D = ``MENISCUS_DRIVE``, not the liquid's γ. Three things were
  measured (water, b = 300 µm,
  300 Pa, ds = 15 µm, 4 mm): the CSF's particle-scale noise is not damped below Oh ≈ 0.07
  (at ds = 30 µm fronts broke up within 3000 steps at Oh = 0.041, γ = 20 mN/m); and the contact
  line drags, bulging the meniscus forward into a back pressure that grows with γ_p: the
  column ran 1.3 %, 4.7 % and 14 % behind the lumped curve at γ_p = 6.7, 13.6 and 26.7 mN/m
  (η from the leading edge +0.9 %, +5.1 %, +17 %) before the net-force removal below, and
  3.6 % (η +3.0 %) at 13.2 mN/m with it. And the meniscus' back pressure, the channel's linear
  pressure profile extrapolated to the front, is ≈ 0.02 γ_p/b (power law, 30 Pa, 20 µm, mean of
  15 snapshots: 0.64 ± 0.12 Pa at γ_p = 8.4 mN/m, 0.27 ± 0.10 at 0.9, 0.09 ± 0.13 at 0.5): the
  last bound keeps it below 0.5 % of the drive. It binds only where the drive is small (the
  shipped power law: 1.8 mN/m instead of 13.9; over its whole run the edge's R² against the
  lumped curve went 0.985 → 0.988). The shape needs only a small capillary number μU/γ_p
  (recorded in the run file);
* the interface meets the walls at 90° (sph.channel.wetting) and the step's net surface force is
  removed, as for a drop (sph.surface_force), so the meniscus carries no pressure of its own
  and the whole p_c = 2γ cos θ (1/b + 1/w) stays in the inlet's drive, as without the surface
  force. Without the removal the bulge's push is felt where the drive is small: the power-law
  case (30 Pa) gave an edge R² of 0.90 and n = 0.71 for 0.6;
* the surface particles' pressure has its kernel-truncation deficit taken out instead of being
  clamped at p ≥ 0 (sph.channel.surface_pressure), so that the surface rows are held to the liquid.

With ``"none"`` the front is a free surface at zero gauge pressure. The lumped counterpart is
driven by ΔP + p_c either way. The front's leading edge is recorded every
step (sph.channel.front). Contact-line particles are kept out of the walls by a short-range guard of
the wall planes (sph.channel.contact).

Start: the column is in the lumped model's quasi-steady state at x0 (``start_position``):
the buffer moves as a plug at the lumped U(x0) and the channel is prefilled to x0 with the
slit profile of the fluid (power law n) at that U, so that p_in starts at its lumped value
instead of the full ΔP. With a tube x0 defaults to 0; without one U(0) is infinite and x0
defaults to 15 % of the end position. The trace's clock is the lumped model's: it starts at
t0 = t_lumped(x0), the time the lumped front takes to reach x0. With the experiment's inlet
(``[channel] inlet = "experiment"``, sph.channel.inlet) the liquid is at rest instead (the
channel prefilled to x0) and the drive is applied at t0 = 0. The buffer's length is the
length the run will fill plus a margin.
"""
from __future__ import annotations

import math

import numpy as np

from frontrheo.theory import capillary_pressure

from ..materials import Fluid
from ..particles import ParticleSet, ParticleType
from ..scenes.base import WALL_LAYERS, Domain, Scene
from ..surface_force import MAX_CURVATURE
from . import lumped
from .schema import ChannelParams

#: buffer length beyond the filled length, in kernel supports
BUFFER_MARGIN_SUPPORTS = 8
#: default clip of the power law's shear rate, relative to the lumped γ̇_a range of the run
SHEAR_RATE_CLIP = (0.05, 100.0)
#: surface-indicator threshold below which fluid particles may carry tension (None: clamp all)
BULK_TENSION = 0.1
#: start position of a run without a tube, as a fraction of its end position
START_FRACTION = 0.15
#: the channel's end is open: liquid may leave it (up to this far) without counting as a leak [m]
OUTLET_REACH = 0.1
#: distance from a wall plane within which the meniscus is turned square to it, in spacings (sph.channel.wetting)
WETTING_REACH = 1.0
#: the meniscus' capillary number μ U_peak/γ_p and particle-scale Ohnesorge number
#: μ/sqrt(ρ0 γ_p ds), the least of each its surface tension γ_p keeps, and the largest share of
#: the drive ΔP + p_c its Laplace scale γ_p/b may reach
MENISCUS_CAPILLARY = 0.02
MENISCUS_OHNESORGE = 0.1
MENISCUS_DRIVE = 0.2
#: free slip at the contact line (sph.channel.contact.ContactLineSlip)
CONTACT_SLIP = True


def _ceil_to(value: float, step: float) -> float:
    return math.ceil(value / step - 1e-9) * step


def _round_to(value: float, step: float) -> float:
    return round(value / step) * step


class Channel(Scene):
    """The channel scene of a case's :class:`~sph.channel.schema.ChannelParams` (``params``),
    ``fluid`` its liquid's density (with K as a nominal viscosity: the scene's viscosity is its
    own, :meth:`attach`)."""

    name = "channel"
    Params = ChannelParams  # parsed by sph.channel.case (three fidelities, unit strings)
    free_surface = True

    def __init__(self, params: ChannelParams, dim: int, spacing: float, fluid: Fluid, h_ratio: float):
        super().__init__(params, dim, spacing, fluid, h_ratio)
        fl, g = params.fluid, params.geometry
        self.channel = g.channel
        self.slice = dim == 2
        self.drive = g.pressure + (0.0 if fl.surface_tension is None else
                                   capillary_pressure(fl.surface_tension, fl.contact_angle, self.channel))
        self.resolved = params.meniscus_resolved
        self.K, self.n = fl.K, fl.n
        ds = spacing
        self.length = _ceil_to(g.length, ds)
        # the length the run fills, hence the buffer
        x_end = params.end_position
        if params.end_time is not None:
            x_t = float(self.lumped_front(params.end_time))
            x_end = x_t if x_end is None else min(x_end, x_t)
        self.x_end = min(x_end, self.length)
        # the run stops at the end position, or without one where the front reaches the channel's end
        self.x_stop = min(params.end_position, self.length) if params.end_position is not None else self.length
        x0 = params.start_position
        if x0 is None:
            x0 = 0.0 if g.tubes else START_FRACTION * self.x_end
        self.x0 = _round_to(x0, ds)
        self.experiment = g.inlet == "experiment"  # at rest until the drive is applied at t = 0
        self.t0 = 0.0 if self.experiment else float(self.lumped_time(self.x0))  # trace time of the start
        self.t_end = float(self.lumped_time(self.x_end))
        if params.end_time is not None:
            self.t_end = min(self.t_end, params.end_time)
        self.buffer = _ceil_to((self.x_end - self.x0) * 1.02 + BUFFER_MARGIN_SUPPORTS * 2 * self.h, ds)
        self.tail = _ceil_to(2 * self.h, ds)  # walls behind the buffer's back face
        self.u0 = 0.0 if self.experiment or not g.tubes and self.x0 == 0 else float(lumped.velocity(
            self.x0, self.drive, self.K, self.n, self.channel, g.tubes, self.slice))
        self.u_peak, _ = (self.u0, 0.0) if self.u0 > 0 else lumped.inertial_peak(self.drive, self.K, self.n, self.channel, g.tubes, self.slice,
                                              fl.density, self.buffer, self.x_end)
        self.u_end = float(lumped.velocity(self.x_end, self.drive, self.K, self.n, self.channel, g.tubes,
                                           self.slice))
        # largest inlet pressure: the full drive without a tube, else the channel's share at the end
        self.p_max = self.drive if not g.tubes else 1.2 * (self.drive - lumped.tube_drop(
            self.u_end, self.K, self.n, self.channel, g.tubes))
        rate = 6.0 / g.height
        so = params.solver
        self.shear_rate_range = (so.shear_rate_min or fl.plateau_shear_rate or SHEAR_RATE_CLIP[0] * rate * self.u_end,
                                 so.shear_rate_max or SHEAR_RATE_CLIP[1] * rate * self.u_peak)
        self.inlet = None
        self.edge = None

    @classmethod
    def of_case(cls, case) -> "Channel":
        """The scene of a parsed sph2d or sph3d case (sph.channel.schema.ChannelCase)."""
        return cls(case.scene_params, case.dimension, case.spacing, Fluid(case.fluid.density, case.fluid.K),
                   case.solver.h_ratio)

    # ------------------------------------------------------------------ lumped counterpart
    def lumped_front(self, t):
        g = self.params.geometry
        return lumped.front(t, self.drive, self.K, self.n, self.channel, g.tubes, self.slice)

    def lumped_time(self, x):
        g = self.params.geometry
        return lumped.front_time(x, self.drive, self.K, self.n, self.channel, g.tubes, self.slice)

    # ------------------------------------------------------------------ geometry
    def _cross(self):
        g = self.params.geometry
        return (g.height,) if self.dim == 2 else (g.height, g.width)

    @property
    def area(self) -> float:
        """Cross-section of the buffer: b (2D, per unit depth) or b w (3D)."""
        return float(np.prod(self._cross()))

    def particles(self) -> ParticleSet:
        cross = self._cross()
        fluid = self.fluid_block((-self.buffer,) + (0.0,) * len(cross), (0.0,) + cross)
        fluid.v[:, 0] = self.u0
        if self.x0 > 0:  # prefilled channel with the slit profile of the fluid at U(x0)
            filled = self.fluid_block((0.0,) + (0.0,) * len(cross), (self.x0,) + cross)
            b, n = self.params.geometry.height, self.n
            eta = np.abs(2.0 * filled.x[:, 1] / b - 1.0)
            filled.v[:, 0] = self.u0 * (2 * n + 1) / (n + 1) * (1.0 - eta ** ((n + 1) / n))
            fluid = ParticleSet.concatenate(fluid, filled)
        walls = self.wall_shell((-self.buffer - self.tail,) + (0.0,) * len(cross), (self.length,) + cross,
                                open_axes=((0, -1), (0, 1)))
        return ParticleSet.concatenate(fluid, walls)

    def domain(self) -> Domain:
        cross = self._cross()
        t = WALL_LAYERS * self.spacing
        x_lo = -self.buffer - self.tail
        return Domain(lower=(x_lo,) + (-t,) * len(cross),
                      upper=(self.length + 4 * self.h,) + tuple(c + t for c in cross),
                      periodic=(False,) * self.dim,
                      region_lower=(x_lo,) + (-0.5 * self.spacing,) * len(cross),
                      region_upper=(self.length + OUTLET_REACH,) + tuple(c + 0.5 * self.spacing for c in cross))

    def reference_velocity(self, surface_tension: float = 0.0) -> float:
        return self.u_peak

    def sound_speed(self) -> float:
        """c0 = max(10 U_peak, sqrt(100 p_max/ρ0), c_free): |Δρ/ρ0| ≲ 1 % at the largest
        pressure (or the surface force's largest, γ_p κ_max), and no lower than the c_free =
        cfl h/Δt_ν at which the acoustic step equals
        the viscous one (Δt_ν = C_ν h²/ν_max, sph.integrator): where viscosity limits the
        step (viscous and shear-thinning liquids) a stiffer fluid costs nothing (the shipped
        power-law liquid at 15 µm with the thesis' C_ν = 0.25/9: c0 1.7 → 9.2 m/s, same Δt,
        and the bulk density error over the first 7 ms 1.3–2.6 % → 0.2–0.5 %)."""
        so = self.params.solver
        if so.sound_speed is not None:
            return so.sound_speed
        nu_max = self.viscosity_max / self.fluid.density
        c_free = so.cfl * nu_max / (so.diffusion_number * self.h)
        # and the largest Laplace pressure the surface force can make (sph.simulation)
        p_max = max(self.p_max, self.meniscus_tension * (self.dim - 1) * MAX_CURVATURE / self.h)
        return max(10.0 * self.u_peak, math.sqrt(100.0 * p_max / self.fluid.density), c_free)

    @property
    def reference_viscosity(self) -> float:
        """μ at the lumped wall shear rate 6U/b of the end of the run [Pa·s]."""
        return self.K * (6.0 * max(self.u_end, 1e-12) / self.params.geometry.height) ** (self.n - 1.0)

    @property
    def meniscus_tension(self) -> float:
        """γ_p, the surface tension the particles carry [N/m]: 0 unless the meniscus is
        resolved, then min(γ, μ U_peak/Ca, μ²/(ρ0 ds Oh²), D b (ΔP + p_c)) with μ the
        reference viscosity."""
        if not self.resolved:
            return 0.0
        mu = self.reference_viscosity
        quasi_static = mu * self.u_peak / MENISCUS_CAPILLARY
        stable = mu**2 / (self.fluid.density * self.spacing * MENISCUS_OHNESORGE**2)
        no_drag = MENISCUS_DRIVE * self.params.geometry.height * self.drive
        return min(self.params.fluid.surface_tension, quasi_static, stable, no_drag)

    @property
    def viscosity_max(self) -> float:
        """The largest dynamic viscosity of the run [Pa·s] (power law: at the low clip)."""
        return self.K * self.shear_rate_range[0] ** (self.n - 1.0) if self.n != 1.0 else self.K

    # ------------------------------------------------------------------ the step's stages
    def attach(self, solver) -> None:
        """The channel's stages of the step (sph.channel.stages) and, for a power law, its
        viscosity model."""
        from .contact import ContactLineSlip, WallGuard
        from .front import LeadingEdge
        from .inlet import PressureInlet
        from .stages import ChannelStages
        from .surface_pressure import BulkTension, DeficitPressure
        from .wetting import NeutralWetting

        g = self.params.geometry
        fluid = solver.f.kind.to_numpy() == ParticleType.FLUID
        self.inlet = PressureInlet(solver.f, self.drive, self.K, self.n,
                                   lumped.inlet_balance(g.inlet, self.n, self.channel, g.tubes, self.slice,
                                                        self.fluid.density),
                                   self.area, self.spacing, float(solver.f.mass.to_numpy()[fluid].sum()),
                                   self.fluid.density)
        self.edge = LeadingEdge(solver.f, self.spacing, self.length + 4 * self.h, self._cross())
        self.guard = WallGuard(solver.f, self.spacing, self._cross(), max(self.u_peak, 1e-3),
                               solver.config.c0)
        self.slip = (ContactLineSlip(solver.f, solver.walls.surface_share, reach=2 * self.h)
                     if CONTACT_SLIP else None)
        if self.n != 1.0:
            from ..viscosity import PowerLaw

            solver.viscosity = PowerLaw(solver.f, solver.grid, solver.kernel, self.K, self.n,
                                        *self.shear_rate_range, self.spacing)
        wetting = deficit = None
        if self.resolved:  # the channel side of the buffer (its back face is the inlet's)
            x_inlet = -0.5 * BUFFER_MARGIN_SUPPORTS * 2 * self.h
            wetting = NeutralWetting(solver.f, self._cross(), WETTING_REACH * self.spacing, x_inlet)
            deficit = DeficitPressure(solver.f, solver.eos, self.spacing, self.h, x_inlet)
        solver.stages = ChannelStages(
            solver.f, solver.grid, self.inlet, self.edge, self.guard, self.slip, wetting, deficit,
            None if BULK_TENSION is None else BulkTension(solver.eos, BULK_TENSION), self.x_stop,
            dry_cause=self.dry_cause)

    @property
    def dry_cause(self) -> str:
        """Why the inlet buffer ran dry: it holds the liquid that fills the channel to
        :attr:`x_end` (where the lumped front is at the end time, the end position or the channel's
        end) and the SPH front filled more before it stopped."""
        if self.x_end < self.x_stop:
            return (f"it holds the liquid to fill the channel to {self.x_end * 1e3:.4g} mm, where the lumped "
                    "front is at end_time, and the front ran ahead of the lumped one; give end_position "
                    "or a shorter end_time")
        return (f"it holds the liquid to fill the channel to {self.x_end * 1e3:.4g} mm, where the run stops, "
                "and the front's column outran it")

    def diagnostics(self, solver) -> dict[str, float]:
        """Inlet and front state after the last step; the pressures' means are since the
        previous row."""
        inlet, edge = self.inlet.read(), self.edge.read()
        U = inlet["u"]
        g = self.params.geometry
        mu = self.K * max(6.0 * abs(U) / g.height, 1e-12) ** (self.n - 1.0)
        return {
            "front_m": edge["front"], "detached_particles": float(edge["detached"]),
            "contact_line_m": edge["contact_line"],
            "guard_particles": float(self.guard.count()),
            "slip_wall_particles": float(self.slip.count()) if self.slip is not None else 0.0,
            "inlet_pressure_Pa": inlet["p_in"], "inlet_pressure_mean_Pa": inlet["p_in_mean"],
            "inlet_probe_mean_Pa": inlet["p_probe_mean"], "inlet_probe_Pa": inlet["p_probe"],
            "inlet_acceleration_m_per_s2": inlet["a_in"], "tube_drop_Pa": inlet["viscous"],
            "inlet_kinetic_drop_Pa": inlet["kinetic"], "inlet_inertia_drop_Pa": inlet["inertia"],
            "inlet_column_m": inlet["column"], "inlet_feedforward_m_per_s2": inlet["a_ff"],
            "buffer_velocity_m_per_s": U, "flow_rate_m3_per_s": U * g.height * g.width,
            "buffer_mass_kg": inlet["mass"], "buffer_back_m": inlet["x_back"],
            "reynolds": self.fluid.density * abs(U) * g.height / mu,
        }
