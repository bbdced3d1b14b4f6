"""The weakly-compressible SPH step (thesis chapters 2.11 and 3, docs/physics.md SPH section).

A step is a run of consecutive loops of one kernel (:meth:`Solver._loops_of_a_step`):

    kick–drift (Verlet) → density (summation) and EOS (Tait) → [CSF normals] → [wall BC (Adami)]
    → [viscosity pass] → [the scene's survey] → forces and second half kick → next Δt
    (Eq. 2.69 + CFL)

with the scene's additions (sph.stages: the channel's inlet, contact line and front) as device
functions of those loops and loops of its own, so that no stage needs the host. Each particle is
kicked in the force loop as soon as its acceleration is known (the viscous terms read the
neighbours' velocities from ``v_seen``, which the density loop fills), unless something must
act on the accelerations first (the CSF's net force, removed after the force loop; a scene's
``accelerate``): then in a finish loop of its own. One launch takes up to
:attr:`Solver.steps_per_launch` steps, the next Δt computed on the device after each
(sph.integrator). It stops early after a step that reaches ``t_stop`` (the next output), went
wrong (a leak, a non-finite velocity) or that the scene stops at, and right after a drift that
made the neighbour lists stale; the loops left visit no particle (``ParticleFields.stepping``).
In the last case the host rebuilds the lists, and the rest of that step is a launch of its own.
A launch costs 20–35 µs of Python and its first parallel loop ~70 µs to wake the thread pool,
against ~12 µs for each further loop.

Density by summation (thesis Eq. 3.2), over fluid and wall particles:

    ρ_i = Σ_j m_j W_ij   (self included).

Acceleration of a fluid particle i (thesis Eq. 2.63 in the symmetric form of Eq. 3.4):

    a_i = − Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij                (pressure)
          + C Σ_j m_j 4 ν_ij (r_ij·∇_i W_ij) v_ij / ((ρ_i+ρ_j)(r_ij² + 0.01 h²))   (viscosity)
          + Σ_j F_ij / m_i                                          (Wang pair potential)
          − Σ_j m_j R (W_ij/W(ds))⁴ ∇_i W_ij                         (anti-clumping)
          + S γ κ_i ∇c_i / ρ0                                       (or: continuum surface force)
          + g                                                       (body force)

Surface tension is one of two models: the pair potential with its anti-clumping term (the
thesis' model), or the continuum surface force of :mod:`sph.surface_force` (normals from the
colour gradient of the density loop, smoothed in one extra pass; curvature and force in the
force loop; its net force removed after it).

The anti-clumping term is Monaghan's artificial pressure (J. Comput. Phys. 159, 2000) for the
pairs the pair potential acts on, with R = |P_coh|/ρ0² and P_coh the cohesive (negative) pair
virial pressure of the bulk lattice (sph.pair_potential.cohesive_pressure). The attraction is a
tension carried by the pair force; without this term it clumps particles into pairs and
triplets (a tensile instability: kernel gradients vanish at r → 0, so pressure cannot separate
two particles that the cohesion pushes together). Being ∝ W⁴ it acts at r ≲ ds only.

with the wall particles' p, ρ and ghost velocity from :mod:`sph.walls`, and C the lattice
normalisation of the viscous Laplacian (1.021 in 2D, 1.014 in 3D; sph.viscosity). The pair force acts
between the type pairs of the ε table (fluid–fluid only for now; a wall–fluid ε is where
wetting would enter). Also stored per particle: the virial Σ_j r_ij·F_ij of all conservative
pair forces (pressure, pair potential, anti-clumping), whose ρ_i/(2 d m_i) multiple is the
mechanical pressure of the droplet diagnostics, and the surface indicator h |Σ_j (m_j/ρ0) ∇W_ij|.
"""

import logging
import math
import sys

import numpy as np
import taichi as ti

from .eos import TaitEOS
from .errors import SolverError
from .fields import ParticleFields
from .integrator import DRIFT_SLOTS, KICK_SLOTS, VelocityVerlet
from .kernels import WendlandC2, wendland
from .launch_record import CLOCK, LAST_DT, RECORDS, STALE, TAKEN, check_status, step_records
from .neighbours import CellGrid
from .pair_potential import WangPotential, cohesive_pressure
from .particles import N_TYPES, ParticleSet, ParticleType
from .solver_config import SKIN, SolverConfig, max_neighbours
from .stages import SceneStages
from .surface_force import SurfaceForce, capillary_time_step
from .viscosity import Newtonian, gradient_correction, laminar_term, lattice_correction
from .walls import AdamiWalls

log = logging.getLogger(__name__)

#: the most steps one launch takes (module docstring). 2D drop, 10 K particles, h = 1.3 ds: the
#: step takes 10–15 % less time than with a launch per step, the same at 3 and at 4, whose
#: kernel compiles in 1.45 s against 1.0 s (0.26 s for one step); the loops are unrolled
STEPS_PER_LAUNCH = 3


@ti.data_oriented
class Solver:
    """WCSPH solver of the particles of a scene under ``config``."""

    def __init__(self, particles: ParticleSet, config: SolverConfig):
        if particles.dim != config.dim:
            raise ValueError("particle set and config disagree on the dimension")
        self.config = config
        self.dim = config.dim
        self.n_fluid = particles.count(ParticleType.FLUID)
        self.f = ParticleFields(particles)
        self.kernel = WendlandC2(config.h, config.dim)
        self.eos = TaitEOS(config.rho0, config.c0, clamped=config.free_surface)
        self.grid = CellGrid(self.f, config.lower, config.upper, self.kernel.support,
                             config.periodic, max_neighbours(config.h_ratio * (1 + SKIN), config.dim),
                             skin=SKIN * self.kernel.support)
        self.pair = WangPotential(config.sigma if config.sigma > 0 else config.spacing)
        if self.pair.rc > self.kernel.support * (1.0 + 1e-12):  # r_c = 2h up to rounding
            raise ValueError("pair-potential cutoff exceeds the kernel support")
        # ε(fluid, type): fluid–fluid only (module docstring)
        self.eps_fluid = tuple(float(config.epsilon) if t == ParticleType.FLUID else 0.0
                               for t in range(N_TYPES))
        self.has_pair = bool(config.epsilon != 0.0)
        self.has_csf = bool(config.surface_tension > 0.0)
        if self.has_pair and self.has_csf:
            raise ValueError("choose one surface-tension model: the pair potential or the CSF")
        self.csf, self.dt_capillary = None, math.inf
        if self.has_csf:
            self.csf = SurfaceForce(self.f, self.grid, self.kernel, config.surface_tension,
                                    config.spacing, config.rho0, config.csf_calibration)
            self.dt_capillary = capillary_time_step(config.rho0, config.h, config.surface_tension)
        # anti-clumping term: R = |P_coh|/ρ0², f = W(r)/W(ds)
        self.w_ds = float(wendland(config.spacing, config.h, config.dim))
        self.r_art = abs(cohesive_pressure(config.epsilon, self.pair.sigma, config.spacing,
                                           config.dim)) / config.rho0**2
        self.g = ti.Vector(list(config.gravity))
        self.eta2 = 0.01 * config.h**2
        self.visc_correction = lattice_correction(config.spacing, config.h, config.dim)
        self.pressure_correction = (gradient_correction(config.spacing, config.h, config.dim)
                                    if config.gradient_correction else 1.0)
        self.vec = ti.types.vector(self.dim, float)
        self.density_acc = ti.types.struct(rho=float, grad=self.vec)
        self.force_acc = ti.types.struct(a=self.vec, visc=self.vec, virial=float, v=self.vec, p_rho2=float,
                                         nu=float, rho=float, m=float,
                                         n=self.vec, curv=float, moment=float)  # n, curv, moment: CSF
        self._initialised = False
        #: the viscosity model and the scene's additions to the step (sph.stages); a scene may
        #: replace either before :meth:`initialise` (the step's kernel compiles with them)
        self.viscosity = Newtonian(self.f, config.mu)
        self.stages = SceneStages()
        self.walls = AdamiWalls(self.f, self.grid, self.kernel, self.eos, config.gravity,
                                config.mu / config.rho0)
        self.integrator = VelocityVerlet(self.f, config.region_lower, config.region_upper,
                                         config.lower, config.upper, config.periodic,
                                         self.grid.x_build, config.h, config.c0, config.cfl,
                                         config.diffusion_number, self.dt_capillary)
        #: steps one launch takes at most (the loops are unrolled: compile-time)
        self.steps_per_launch = STEPS_PER_LAUNCH
        self.launches = 0  # kernel launches of steps
        self.t = 0.0
        self.steps = 0
        self.dt = 0.0  # the next step's Δt
        self.last_dt = 0.0  # the last step's

    def __setattr__(self, name, value):
        if name in ("viscosity", "stages", "steps_per_launch") and getattr(self, "_initialised", False):
            raise RuntimeError(f"set the solver's {name} before initialise(): the step has compiled")
        super().__setattr__(name, value)

    # ------------------------------------------------------------------ stages
    @ti.func
    def _density_task(self, i, j, r, r2, acc: ti.template()):
        rr = ti.sqrt(r2)
        mj = self.f.mass_of(j)
        acc.rho += mj * self.kernel.value(rr)
        acc.grad += mj * self.kernel.grad_factor(rr) * r

    @ti.func
    def density_loop(self):
        """Summation density and Tait pressure of the fluid particles (the scene may change the
        pressure: sph.stages), and the surface indicator s_i = h |Σ_j (m_j/ρ0) ∇W_ij| (≈ 0 in
        the bulk, O(1) at a free surface). Each also shows its neighbours' viscous terms its own
        velocity (``v_seen``), so that the force loop may kick in place."""
        for i in range(self.f.stepping[None]):
            if self.f.kind[i] == ParticleType.FLUID:
                acc = self.density_acc(rho=self.f.mass_of(i) * self.kernel.self_value, grad=self.vec(0.0))
                self.grid.for_each_neighbour(i, self._density_task, acc)
                rho = acc.rho
                s = self.kernel.h * acc.grad.norm() / self.eos.rho0
                p = self.stages.pressure(i, rho, s, self.eos.pressure(rho))
                self.f.rho[i] = rho
                self.f.volume[i] = self.f.mass_of(i) / rho
                self.f.p[i] = p
                self.f.p_rho2[i] = p / (rho * rho)
                self.f.v_seen[i] = self.f.v[i]
                if ti.static(self.viscosity.per_density):
                    self.f.nu[i] = self.viscosity.kinematic(rho)
                self.f.surface[i] = s
                if ti.static(self.has_csf):
                    self.csf.set_raw_normal(i, acc.grad, s)

    @ti.func
    def _epsilon(self, kind_j):
        """ε between a fluid particle and one of type ``kind_j``: the ε table's fluid row, as
        compile-time constants over the types present (one constant if there is one type)."""
        eps = 0.0
        if ti.static(len(self.f.types) == 1):
            eps = self.eps_fluid[self.f.types[0]]
        else:
            for t in ti.static(self.f.types):
                if ti.static(self.eps_fluid[t] != 0.0):
                    eps = ti.select(kind_j == t, self.eps_fluid[t], eps)
        return eps

    @ti.func
    def _force_task(self, i, j, r, r2, acc: ti.template()):
        mj = self.f.mass_of(j)
        rr = ti.sqrt(r2)
        gf = self.kernel.grad_factor(rr)
        # the conservative pair forces, F_ij = m_i c r_ij: pressure, anti-clumping, pair potential
        c = -mj * (acc.p_rho2 + self.f.p_rho2[j]) * gf
        if ti.static(self.pressure_correction != 1.0):
            c *= self.pressure_correction
        if ti.static(self.has_pair):
            eps = self._epsilon(self.f.kind[j])
            art = ti.select(eps != 0.0, self.r_art, 0.0)  # branch-free: where ε = 0, both terms are 0
            fw = self.kernel.value(rr) / self.w_ds
            fw2 = fw * fw
            c -= mj * art * fw2 * fw2 * gf
            c += self.pair.force_factor(r2, eps) / acc.m
        acc.a += c * r
        acc.virial += acc.m * c * r2
        grad_w = gf * r
        acc.visc += laminar_term(mj, acc.nu, self.f.nu[j], acc.rho, self.f.rho[j], r, r2, grad_w,
                                 acc.v - self.f.v_seen[j], self.eta2)

    @ti.func
    def force_loop(self, dt, kick: ti.template()):
        """Acceleration of every fluid particle (pressure, viscosity, pair force, surface force,
        gravity); with ``kick``, its second half kick of ``dt`` as soon as it is known (it is
        still in the core's cache)."""
        for i in range(self.f.stepping[None]):
            if self.f.kind[i] == ParticleType.FLUID:
                acc = self.force_acc(a=self.vec(0.0), visc=self.vec(0.0), virial=0.0, v=self.f.v[i], p_rho2=self.f.p_rho2[i],
                            nu=self.f.nu[i], rho=self.f.rho[i], m=self.f.mass_of(i),
                            n=self.vec(0.0), curv=0.0, moment=0.0)
                self.grid.for_each_neighbour(i, self._force_task, acc)
                if ti.static(self.has_csf):
                    acc.n = self.csf.normal[i]
                    if acc.n.norm_sqr() > 0.0:  # κ_i only counts where i has a normal
                        self.grid.for_each_neighbour(i, self.csf.curvature_task, acc)
                a = acc.a + self.visc_correction * acc.visc + self.g
                if ti.static(self.has_csf):
                    a_csf = self.csf.acceleration(acc.n, self.f.surface[i], acc.curv, acc.moment)
                    self.csf.add_to_net(acc.m, a_csf)
                    a += a_csf
                self.f.a[i] = a
                self.f.virial[i] = acc.virial
                if ti.static(kick):
                    self.integrator.kick_one(i, dt)

    @ti.func
    def finish_loop(self, dt):
        """After the force loop, where the kick must wait: the CSF's net force removed, the
        scene's accelerations (sph.stages), and the second half kick of ``dt``."""
        self.integrator.begin_kick()
        mean = self.vec(0.0)
        if ti.static(self.has_csf):
            mean = self.csf.net_mean()
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.stepping[None]):
            if self.f.kind[i] == ParticleType.FLUID:
                a = self.f.a[i]
                if ti.static(self.has_csf):
                    if self.csf.normal[i].norm_sqr() > 0.0:
                        a -= mean
                self.f.a[i] = self.stages.accelerate(i, a)
                self.integrator.kick_one(i, dt)
        if ti.static(self.has_csf):
            self.csf.reset_net()

    @ti.func
    def _loops_of_a_step(self, dt, drift: ti.template(), host: ti.template()):
        """[kick–drift], density, [CSF normals], [wall BC], [viscosity], [the scene's survey],
        forces and kick, as consecutive loops."""
        if ti.static(drift):
            self.integrator.drift_loop(dt)
            self._check_the_lists(dt, host)
        self.density_loop()
        if ti.static(self.has_csf):
            self.csf.smooth_loop(self.stages)
        if ti.static(self.f.has_walls):
            self.walls.apply_loop()
        if ti.static(not self.viscosity.per_density):
            self.viscosity.update_loop()
        self.stages.survey()
        if ti.static(self.has_csf or self.stages.accelerates):
            self.force_loop(dt, False)
            self.finish_loop(dt)
        else:
            self.integrator.begin_kick()
            self.force_loop(dt, True)

    @ti.func
    def _check_the_lists(self, dt, host: ti.template()):
        """After a drift of :meth:`_advance`: if it made the lists stale, stop the launch
        (``stepping`` = 0) and leave the rest of the step of ``dt`` to the host."""
        if self.f.stepping[None] > 0 and self.grid.moved_too_far(self.integrator.displacement2()):
            self.integrator.publish(host, DRIFT_SLOTS)
            host[STALE] = 1.0
            host[LAST_DT] = dt
            self.f.stepping[None] = 0

    @ti.func
    def _close_a_step(self, dt, t_stop, drift: ti.template(), host: ti.template()):
        """After a step of :meth:`_advance` that ran: the next Δt, the status, the clock and the
        step's record (:meth:`records`) into ``host``, and stop the launch if t reached
        ``t_stop``, the step went wrong (the host reports it) or the scene stops. Without
        ``drift``, the drift's slots are already there (and the displacement zeroed by the
        rebuild)."""
        if self.f.stepping[None] > 0:
            self.integrator.finish_step()
            if ti.static(drift):
                self.integrator.publish(host, DRIFT_SLOTS)
            self.integrator.publish(host, KICK_SLOTS)
            base = RECORDS + ti.cast(host[TAKEN], ti.i32) * (1 + self.stages.record_slots)
            host[TAKEN] += 1.0
            host[CLOCK] += dt
            host[LAST_DT] = dt
            host[base] = host[CLOCK]
            self.stages.close(host, base + 1)
            if host[CLOCK] >= t_stop or self.integrator.went_wrong() or self.stages.stop():
                self.f.stepping[None] = 0

    @ti.kernel
    def _advance(self, dt: float, drift: ti.template(), t_stop: ti.f64, host: ti.types.ndarray()):
        """With ``drift``, up to :attr:`steps_per_launch` steps, the first of ``dt``, the next
        of the Δt the last computed, until the launch stops (:meth:`_check_the_lists`,
        :meth:`_close_a_step`); without, the loops after the drift of a step of ``dt``: the
        rest of one whose drift made the lists stale, once they are rebuilt, or the state at
        t = 0 (``dt`` = 0)."""
        for k in ti.static(range(self.steps_per_launch if drift else 1)):
            step_dt = dt
            if ti.static(k > 0):
                step_dt = self.integrator.status[7][None]
            self._loops_of_a_step(step_dt, drift, host)
            self._close_a_step(step_dt, t_stop, drift, host)
        self.f.stepping[None] = self.f.n

    # ------------------------------------------------------------------ step
    def _update_lists(self) -> None:
        """Rebuild the neighbour lists if the drift made them stale."""
        try:
            if self.grid.stale(self.integrator.moved2()):
                self.grid.update()
                self.integrator.lists_rebuilt()
        except OverflowError as exc:
            raise SolverError(f"at t = {self.t:.6g} s (step {self.steps}): {exc}") from None

    def _check(self, status) -> None:
        check_status(status, self.t, self.steps, lambda: self.f.to_numpy("x")["x"], self.stages)

    def _start(self) -> np.ndarray:
        """The host array of a launch, its record of steps emptied."""
        host = self.integrator.host
        host[TAKEN], host[CLOCK], host[STALE] = 0.0, self.t, 0.0
        return host

    def initialise(self) -> None:
        """The state at t = 0 (densities, pressures, wall BC, accelerations; the scene's
        record, :meth:`records`) and the first Δt. Set the viscosity model and the scene's
        stages before: the step compiles with them."""
        rows = self.steps_per_launch * (1 + self.stages.record_slots)
        self.integrator.host = np.zeros(RECORDS + rows)
        self._initialised = True
        self._update_lists()
        self._advance(0.0, False, self.t, self._start())
        self._after_step()

    def _after_step(self) -> None:
        """Check the status and take the next Δt from it."""
        status = self.integrator.host
        self._check(status)
        self.dt = float(status[7])

    def records(self) -> np.ndarray:
        """One row per step of the last :meth:`advance` (of :meth:`initialise`: the state at
        t = 0): t [s] after the step, then the scene's ``record_slots`` (sph.stages)."""
        return step_records(self.integrator.host, 1 + self.stages.record_slots)

    def advance(self, t_stop: float | None = None) -> int:
        """Take steps in one launch while t < ``t_stop`` [s] (None: one step), up to
        :attr:`steps_per_launch`, and fewer where the scene stops; return the number taken
        (:attr:`last_dt`: the Δt of the last, :meth:`records`: a row each)."""
        if not self._initialised:
            raise RuntimeError("initialise() the solver before stepping")
        t_stop = self.t if t_stop is None else min(t_stop, sys.float_info.max)  # finite: fast math
        host = self._start()
        self._advance(self.dt, True, t_stop, host)
        self.launches += 1
        if host[STALE]:  # the launch stopped after a drift: rebuild, and finish that step
            self._update_lists()
            self._advance(float(host[LAST_DT]), False, t_stop, host)
            self.launches += 1
        taken, self.t, self.last_dt = int(host[TAKEN]), float(host[CLOCK]), float(host[LAST_DT])
        self.steps += taken
        self._after_step()
        return taken

    def step(self) -> float:
        """Advance one step of the current Δt; return the Δt taken."""
        self.advance()
        return self.last_dt
