"""A case turned into a running simulation: scene → particles → solver, and the time loop.

Every run steps through :meth:`TimeLoop.run`: the generic scenes' :class:`Simulation` here and
the channel's (sph.channel.simulation). It writes a row of diagnostics and a particle snapshot
at each one's :class:`Cadence` and at the end of the run's :class:`Schedule`, and calls the
run's :class:`RunWatch` after each launch of steps: what the run watches besides (the channel's
front trace), which may end the run.

Call after ``ti.init`` (entry points only). Resolved parameters (c0, ε, σ, where ε came from)
are kept in :attr:`Simulation.parameters` and written to the output file.
"""
import logging
import math
from dataclasses import dataclass

from . import calibration
from .case import Case
from .diagnostics import Diagnostics
from .materials import epsilon_unit
from .pair_potential import CUTOFF_RATIO, cohesive_pressure, sigma_for_support
from .particles import ParticleType
from .scenes.base import scene_attributes
from .scenes.registry import SCENES
from .solver import Solver, SolverConfig
from .surface_force import MAX_CURVATURE

log = logging.getLogger(__name__)

#: a run ends at the first launch whose time reaches this fraction of its end time (below it
#: by a rounding error counts as reaching it)
END_FRACTION = 1 - 1e-12


@dataclass(frozen=True)
class Cadence:
    """When an output recurs: at t = 0, then ``interval`` [s] after the last one taken or,
    where ``aligned``, at the next multiple of the interval (the same times whatever the step);
    a time within ``slack`` [s] below the one due counts as reaching it, and a launch stops
    there (the generic scenes' slack: 1e-12 of the end time, the rounding error of a sum of
    steps; the channel's, whose launches are single steps: none)."""

    interval: float
    aligned: bool = False
    slack: float = 0.0

    def after(self, t: float) -> float:
        """The time the next output is due at, one being taken at ``t``."""
        if self.aligned:
            return (math.floor(t / self.interval + 1e-9) + 1) * self.interval
        return t + self.interval


@dataclass(frozen=True)
class Schedule:
    """A run's end ``end`` (solver time [s], reached at :data:`END_FRACTION` of it) and the
    cadences of its diagnostics rows and snapshots."""

    end: float
    rows: Cadence
    snapshots: Cadence


class RunWatch:
    """What a run watches besides its rows and snapshots (:meth:`TimeLoop.run`): nothing here;
    the channel's front (sph.channel.simulation.FrontWatch)."""

    def observe(self, solver, writer) -> bool:
        """After the solver's initialisation and after each launch (the steps it took:
        sph.solver.Solver.records): take what is due into ``writer`` (sph.output.RunWriter);
        return whether the run ends here."""
        return False

    def next_stop(self) -> float:
        """The solver time [s] at which the next launch is to stop for this watch."""
        return math.inf

    def finish(self, solver, writer) -> None:
        """After the last launch and its row and snapshot."""


class TimeLoop:
    """A scene's solver stepped through its schedule: the loop of every run. Subclasses set
    ``solver`` (sph.solver.Solver), ``scene``, ``diagnostics`` (sph.diagnostics.Diagnostics)
    and ``schedule`` (:class:`Schedule`), and may set ``watch``."""

    watch = RunWatch()

    def sample(self) -> dict[str, float]:
        """One diagnostics row: time, step, Δt, the run-wide and the scene's diagnostics."""
        row = {"time_s": self.solver.t, "step": float(self.solver.steps), "dt_s": self.solver.dt}
        row.update(self.diagnostics.compute())
        row.update(self.scene.diagnostics(self.solver))
        return row

    def snapshot(self) -> dict:
        return self.solver.f.to_numpy("x", "v", "rho", "p")

    def run(self, writer, progress=None) -> None:
        """Initialise the solver and step it to the schedule's end, or until the watch ends the
        run, in launches (sph.solver.Solver.advance) that stop at the next row, snapshot, stop
        of the watch or the end; rows and snapshots go to ``writer`` (sph.output.RunWriter) as
        they fall due and at the end; ``progress(t, dt, steps)`` after each launch."""
        plan, solver, watch = self.schedule, self.solver, self.watch
        rows, snapshots = plan.rows, plan.snapshots
        end = plan.end * END_FRACTION
        solver.initialise()
        next_row = next_snap = 0.0
        while True:
            over = watch.observe(solver, writer)
            t = solver.t
            done = over or t >= end
            if t >= next_row - rows.slack or done:
                writer.add_row(self.sample())
                next_row = rows.after(t)
            if t >= next_snap - snapshots.slack or done:
                writer.add_snapshot(t, solver.steps, self.snapshot())
                next_snap = snapshots.after(t)
            if done:
                break
            solver.advance(min(end, next_row - rows.slack, next_snap - snapshots.slack, watch.next_stop()))
            if progress is not None:
                progress(solver.t, solver.last_dt, solver.steps)
        watch.finish(solver, writer)


class Simulation(TimeLoop):
    """``csf_calibration`` overrides the stored (K, ℓ/ds) of the continuum surface force (the
    calibration pipeline runs the raw force with (1, 0))."""

    def __init__(self, case: Case, csf_calibration: tuple | None = None):
        self.case = case
        fluid = case.fluid
        self.scene = SCENES[case.scene](case.scene_params, case.dimension, case.spacing, fluid,
                                        case.solver.h_ratio)
        self.particles = particles = self.scene.particles()
        radius = self.scene.calibration_radius()
        csf = case.solver.surface_force == "csf"
        csf_constants = (1.0, 0.0)
        if csf:
            epsilon, k, gamma = 0.0, math.nan, fluid.surface_tension or 0.0
            if csf_calibration is None:
                csf_constants, source = calibration.csf_constants(case.dimension, case.solver.h_ratio)
            else:
                csf_constants = csf_calibration
                source = f"continuum surface force, (K, ℓ/ds) = {csf_calibration} given"
            if not gamma:
                source = "surface tension off"
        elif fluid.surface_tension:
            epsilon, k, source = calibration.epsilon_for(fluid.surface_tension, case.spacing,
                                                         case.dimension, radius)
            gamma = fluid.surface_tension
        elif fluid.epsilon:
            epsilon, source = fluid.epsilon, "given in the case file"
            k, _ = calibration.calibration_constant(case.dimension, None if radius is None else radius / case.spacing)
            gamma = k * epsilon / case.spacing ** (case.dimension - 1)
        else:
            epsilon, k, gamma, source = 0.0, math.nan, 0.0, "surface tension off"
        sigma = sigma_for_support(2.0 * case.solver.h_ratio * case.spacing)
        cohesion = cohesive_pressure(epsilon, sigma, case.spacing, case.dimension)
        # c0 ≥ 10 v_ref, and ρ0 c0² ≥ 100 times the stress the surface force can make: the
        # cohesive pressure |P_coh| of the pair potential (so that it compresses the bulk
        # ≤ 1 %), or the CSF's largest Laplace pressure γ κ_max (a corner, a pinching neck)
        kappa_max = (case.dimension - 1) * MAX_CURVATURE / (case.solver.h_ratio * case.spacing)
        surface_stress = abs(cohesion) + (gamma * kappa_max if csf else 0.0)
        c0 = fluid.sound_speed or 10.0 * max(self.scene.reference_velocity(gamma),
                                             math.sqrt(surface_stress / fluid.density))
        domain = self.scene.domain()
        config = SolverConfig(
            dim=case.dimension, spacing=case.spacing, rho0=fluid.density, mu=fluid.viscosity,
            c0=c0, gravity=self.scene.gravity(), lower=domain.lower, upper=domain.upper,
            periodic=domain.periodic, region_lower=domain.region_lower,
            region_upper=domain.region_upper, epsilon=epsilon, sigma=sigma,
            surface_tension=gamma if csf else 0.0, csf_calibration=csf_constants,
            free_surface=self.scene.free_surface, h_ratio=case.solver.h_ratio,
            cfl=case.solver.cfl, diffusion_number=case.solver.diffusion_number,
            gradient_correction=case.solver.gradient_correction)
        self.solver = Solver(particles, config)
        self.scene.attach(self.solver)
        self.diagnostics = Diagnostics(self.solver)
        self.parameters = {
            "scene": case.scene, "dimension": case.dimension, "spacing_m": case.spacing,
            "smoothing_length_m": config.h, "sound_speed_m_per_s": c0,
            "surface_force": case.solver.surface_force,
            f"epsilon_{epsilon_unit(case.dimension)}": epsilon, "sigma_m": sigma, "cohesive_pressure_Pa": cohesion, "cutoff_m": CUTOFF_RATIO * sigma,
            "surface_tension_target_N_per_m": gamma, "calibration_K": k,
            "csf_K": csf_constants[0], "csf_inset_over_spacing": csf_constants[1],
            "calibration_source": source, "n_fluid": particles.count(ParticleType.FLUID),
            "n_wall": particles.count(ParticleType.WALL), "end_time_s": case.end_time,
            "precision": case.solver.precision,
            "gradient_correction": case.solver.gradient_correction,
            **fluid.attributes(case.dimension), **scene_attributes(case.scene_params),
        }
        log.info("%s %dD: %d fluid + %d wall particles, ds = %.3g m, c0 = %.3g m/s, "
                 "eps = %.4g (%s)", case.scene, case.dimension, self.parameters["n_fluid"],
                 self.parameters["n_wall"], case.spacing, c0, epsilon, source)
        if fluid.surface_tension and any(flag in source for flag in ("UNVALIDATED", "no calibration",
                                                                      "uncalibrated")):
            log.warning("surface tension %.4g N/m: %s; the droplet's Laplace pressure need not "
                        "match it (pipelines/sph_surface_tension.py)", fluid.surface_tension, source)


    @property
    def schedule(self) -> Schedule:
        """To the case's end time, a row every diagnostics interval after the last, the
        snapshots at the multiples of their interval."""
        end, out = self.case.end_time, self.case.output
        slack = 1e-12 * end
        return Schedule(end, Cadence(out.diagnostics_interval, slack=slack),
                        Cadence(out.snapshot_interval, aligned=True, slack=slack))
