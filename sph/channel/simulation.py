"""The channel case at its three fidelities (``model = "lumped" | "sph2d" | "sph3d"``), each
writing a run.h5 that frontrheo reads unchanged (frontrheo.runfile contract).

* ``lumped``: the closed-form front of frontrheo.runfile.lumped_run (docs/physics.md, with the
  channel's f(α), tube and capillary pressure), sampled at 2001 times to the end;
* ``sph2d``/``sph3d``: the SPH channel scene (sph.channel.scene) with the same file layout
  as ``sph run`` (sph.output: /diagnostics, /snapshots, every parameter as an attribute) plus
  the contract (/trace every step, height_m, ..., generator "sph-2d" or "sph-3d"), and
  /trace/x_volume_m: the liquid volume in the channel over its cross-section, the column
  length of a flat front (what the lumped model describes), and /trace/x_edge_m, the leading
  edge (thesis method, sph.channel.front), which leads the column by the front's depth. /trace/x_m
  is one of the two, as ``[output] front`` says ("leading-edge" by default).

The SPH models run through the one time loop of sph.simulation (:class:`ChannelSimulation` is
its channel set-up); the front is its watch (:class:`FrontWatch`): every step's front and buffer
mass come back in the launch's records (sph.channel.stages), and the run ends at the step whose
front reaches the end position (without one, the channel's end: a case whose end time would carry
the front past it stops there, saying so), or at the end time.

The trace's clock is the lumped model's (``trace_time_offset_s`` = t_lumped(x0) added to the
solver time; /diagnostics keep the solver time). Every case key is a root attribute (``case_*``, SI); ``case_toml`` holds the file as written.
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np

from .. import __version__, calibration
from ..particles import ParticleType
from ..runtime import TimeProgress, init_taichi
from ..simulation import Cadence, RunWatch, Schedule, TimeLoop
from .schema import ChannelCase

log = logging.getLogger(__name__)

LUMPED_SAMPLES = 2001
#: diagnostic rows over a run (when the case gives no interval)
DIAGNOSTIC_ROWS = 400
SNAPSHOTS = 20
#: a run with only end_position stops at this multiple of the lumped time to get there
TIME_CAP = 3.0
#: steps per kernel launch of a channel run (sph.solver). The channel's step is a large kernel:
#: unrolled three times it compiles in 10.5 s against 1.9 s for one (water case, 2-core AMD EPYC,
#: no offline cache; 2.2 s against 0.8 s to load from it), which one launch a step costs back only
#: after ~1e5 steps at its ~60 µs of launch and pool wake-up (the shipped cases take 1.7e4 and 5.1e4)
STEPS_PER_LAUNCH = 1


def run_channel(case: ChannelCase, output, arch: str = "cpu", quiet: bool = True,
                init: bool = True) -> dict:
    """Run ``case`` and write ``output`` (atomically); return a summary dict (model, steps,
    wall time, particle counts, final front)."""
    if case.model == "lumped":
        return _run_lumped(case, output)
    if init:
        init_taichi(arch, case.solver.precision, quiet=quiet)
    sim = ChannelSimulation(case)
    with TimeProgress(sim.scene.t_end, quiet=quiet) as progress:
        return sim.write(output, progress)


def run_end(case: ChannelCase, scene) -> float:
    """The solver's time at which an SPH channel run of ``case`` ends at the latest [s]: the
    case's end time, or without one :data:`TIME_CAP` times the lumped time to the end position
    (the solver's clock starts at the trace's t0)."""
    if case.end_time is not None:
        return case.end_time - scene.t0
    return TIME_CAP * (scene.t_end - scene.t0)


def _run_lumped(case: ChannelCase, output) -> dict:
    from dataclasses import replace

    from frontrheo.runfile import lumped_run, write_run
    from frontrheo.theory import capillary_pressure, front_time

    g, fl = case.geometry, case.fluid
    t0 = time.perf_counter()
    drive = g.pressure + (0.0 if fl.surface_tension is None else
                          capillary_pressure(fl.surface_tension, fl.contact_angle, g.channel))
    x_end = min(case.end_position or g.length, g.length)
    t_end = float(front_time(x_end, drive, fl.K, fl.n, g.channel, g.tubes))
    if case.end_time is not None:
        if case.end_position is None and t_end < case.end_time:
            _warn_channel_end(case, t_end)
        t_end = min(t_end, case.end_time)
    t = np.linspace(0.0, t_end, LUMPED_SAMPLES)
    run = lumped_run(t, g.height, g.width, g.pressure, g.tubes, fl.contract())
    wall = time.perf_counter() - t0
    extra = dict(run.extra)
    extra.update(case.attributes())
    extra.update(case_toml=case.text, sph_version=__version__, wall_time_s=wall, drive_Pa=drive,
                 aspect_factor=g.channel.f)
    run = replace(run, extra=extra)
    write_run(output, run)
    return {"model": "lumped", "wall_time_s": wall, "steps": 0, "n_fluid": 0, "n_wall": 0,
            "front_m": float(run.x_m[-1]), "t_end_s": t_end}


def _warn_channel_end(case: ChannelCase, t: float) -> None:
    """Say that the front reached the channel's end at ``t`` (trace clock), before the case's end time."""
    log.warning("the front reached the channel's end (%.4g mm) at t = %.4g ms, before end_time = %.4g ms: "
                "the run stops there", case.geometry.length * 1e3, t * 1e3, case.end_time * 1e3)


class ChannelSimulation(TimeLoop):
    """The SPH channel scene with its solver, stepped to the case's end (sph.simulation.TimeLoop)
    with its front as the run's watch."""

    def __init__(self, case: ChannelCase):
        from ..diagnostics import Diagnostics
        from ..solver import Solver, SolverConfig
        from .scene import Channel

        self.case = case
        self.scene = scene = Channel.of_case(case)
        self.particles = scene.particles()
        domain = scene.domain()
        c0 = scene.sound_speed()
        K, n = case.fluid.K, case.fluid.n
        mu_ref = scene.reference_viscosity
        gamma = scene.meniscus_tension
        csf_constants, csf_source = (1.0, 0.0), "meniscus not resolved"
        if gamma > 0:
            csf_constants, csf_source = calibration.csf_constants(case.dimension, case.solver.h_ratio)
        self.config = SolverConfig(
            dim=case.dimension, spacing=case.spacing, rho0=case.fluid.density, mu=mu_ref, c0=c0,
            gravity=(0.0,) * case.dimension, lower=domain.lower, upper=domain.upper,
            periodic=domain.periodic, region_lower=domain.region_lower, region_upper=domain.region_upper,
            surface_tension=gamma, csf_calibration=csf_constants,
            free_surface=True, h_ratio=case.solver.h_ratio, cfl=case.solver.cfl,
            diffusion_number=case.solver.diffusion_number, gradient_correction=case.solver.gradient_correction)
        self.solver = Solver(self.particles, self.config)
        self.solver.steps_per_launch = STEPS_PER_LAUNCH
        scene.attach(self.solver)
        self.diagnostics = Diagnostics(self.solver)
        self.parameters = dict(case.attributes())
        self.parameters.update({
            "dimension": case.dimension, "spacing_m": case.spacing, "smoothing_length_m": self.config.h,
            "sound_speed_m_per_s": c0, "n_fluid": self.particles.count(ParticleType.FLUID),
            "n_wall": self.particles.count(ParticleType.WALL), "precision": case.solver.precision,
            "drive_Pa": scene.drive, "aspect_factor": 1.0 if scene.slice else case.geometry.channel.f,
            "buffer_length_m": scene.buffer, "channel_length_m": scene.length,
            "initial_velocity_m_per_s": scene.u0, "start_position_m": scene.x0,
            "trace_time_offset_s": scene.t0, "lumped_peak_velocity_m_per_s": scene.u_peak,
            "lumped_end_time_s": scene.t_end, "lumped_end_position_m": scene.x_end,
            "inlet_pressure_max_Pa": scene.p_max, "reference_viscosity_Pa_s": mu_ref,
            "shear_rate_min_1_s": scene.shear_rate_range[0] if n != 1 else math.nan,
            "shear_rate_max_1_s": scene.shear_rate_range[1] if n != 1 else math.nan,
            "viscosity_max_Pa_s": scene.viscosity_max,
            "viscosity_min_Pa_s": K * scene.shear_rate_range[1] ** (n - 1.0) if n != 1 else K,
            "inlet": ("body-force buffer (sph.channel.inlet), p_in = ΔP + p_c − ΔP_tube(Q)"
                      if case.geometry.inlet == "quasi-steady" else "body-force buffer (sph.channel.inlet), the "
                      "experiment's: p_in = ΔP + p_c less frontrheo.inertia's terms upstream of x = 0, from rest"),
            "meniscus": ("shape resolved: continuum surface force of γ_p, square to the walls (sph.channel.wetting); "
                         "p_c added to the inlet pressure" if gamma > 0
                         else "not resolved: p_c added to the inlet pressure"),
            "meniscus_surface_tension_N_m": gamma,
            "meniscus_capillary_number": mu_ref * scene.u_peak / gamma if gamma > 0 else math.nan,
            "calibration_source": csf_source,
        })
        self.watch = FrontWatch(case, scene, self.particles)
        log.info("channel %s: %d fluid + %d wall particles, ds = %.3g m, c0 = %.3g m/s, "
                 "buffer %.3g mm, lumped end %.4g s", case.generator, self.parameters["n_fluid"],
                 self.parameters["n_wall"], case.spacing, c0, scene.buffer * 1e3, scene.t_end)

    @property
    def schedule(self) -> Schedule:
        """To the case's end time, or without one to :data:`TIME_CAP` times the lumped time
        to the end position (the solver's clock, which starts at the trace's t0); over the
        lumped run :data:`DIAGNOSTIC_ROWS` rows and :data:`SNAPSHOTS` snapshots (or one every
        ``[output] snapshot_interval``), each an interval after the last."""
        case, scene = self.case, self.scene
        span = scene.t_end - scene.t0
        return Schedule(run_end(case, scene), Cadence(span / DIAGNOSTIC_ROWS),
                        Cadence(case.output.snapshot_interval or span / SNAPSHOTS))

    def write(self, output, progress=None) -> dict:
        """Run (:meth:`run`, ``progress`` as there) and write ``output`` (atomically,
        sph.output.RunWriter); return the summary of :func:`run_channel`."""
        from ..output import RunWriter

        wall0 = time.perf_counter()
        with RunWriter(output, self.parameters, self.case.text, self.particles) as w:
            self.run(w, progress)
            wall = time.perf_counter() - wall0
            w.file.attrs["wall_time_s"] = wall
        case, solver, front, reason = self.case, self.solver, self.watch.front, self.watch.end_reason
        log.info("channel %s: %d steps in %.1f s, front %.3f mm at t = %.4g s (%s)", case.generator,
                 solver.steps, wall, front * 1e3, solver.t, reason)
        if reason == "channel_end" and case.end_time is not None:
            _warn_channel_end(case, solver.t + self.scene.t0)
        return {"model": case.model, "wall_time_s": wall, "steps": solver.steps,
                "n_fluid": self.parameters["n_fluid"], "n_wall": self.parameters["n_wall"],
                "front_m": front, "t_end_s": solver.t, "end_reason": reason}


class FrontWatch(RunWatch):
    """The channel run's front, watched after each launch (sph.simulation.TimeLoop.run): each
    step's front and buffer mass (its record, sph.channel.stages) into the trace, one sample
    every ``[output] trace_interval``; the fluid's positions at ``[output] frame_rate``; the
    end of the run at the step whose front reaches the end position (or the channel's end). At the end the trace's
    last sample, /trace (:meth:`finish`) and the run's end attributes."""

    def __init__(self, case: ChannelCase, scene, particles):
        self.case, self.scene = case, scene
        self.fluid = particles.kind == ParticleType.FLUID
        self.trace = FrontTrace(scene.t0, float(particles.mass[self.fluid].sum()),
                                1.0 / (case.fluid.density * scene.area))
        self.trace_every = case.output.trace_interval
        self.next_trace = 0.0
        self.fps = case.output.frame_rate
        self.frames = 0
        self.next_frame = 0.0 if self.fps else math.inf  # the k-th frame at the first step from k/fps on
        self.x_stop = scene.x_stop  # the end position, or the channel's end
        self.last = None  # t, front, buffer mass after the last step

    def observe(self, solver, writer) -> bool:
        """The launch's steps into the trace, a frame if one is due; whether the front has
        reached the end position."""
        from .stages import BUFFER_MASS, FRONT

        steps = solver.records()[:, [0, FRONT, BUFFER_MASS]]
        for t, front, mass in steps:
            if t >= self.next_trace - 1e-15:
                self.trace.add(t, front, mass)
                self.next_trace = t + self.trace_every
        self.last = steps[-1]
        t = self.last[0]
        if t >= self.next_frame:
            writer.add_frame(t, t + self.scene.t0, solver.steps, solver.f.to_numpy("x")["x"][self.fluid])
            self.frames += 1
            self.next_frame = self.frames / self.fps * (1 - 1e-12)
        return self.reached

    def next_stop(self) -> float:
        return self.next_frame

    @property
    def reached(self) -> bool:
        """Whether the front has reached the end position (or the channel's end)."""
        return bool(self.last[1] >= self.x_stop)

    @property
    def front(self) -> float:
        """The leading edge after the last step [m]."""
        return float(self.last[1])

    @property
    def end_reason(self) -> str:
        """What ended the run: the end position, the channel's end, the end time, or the time cap."""
        if self.reached:
            return "end_position" if self.case.end_position is not None else "channel_end"
        if self.case.end_time is None:
            return f"time cap ({TIME_CAP:g} × the lumped time): the front stalled"
        return "end_time"

    def finish(self, solver, writer) -> None:
        """The last step into the trace (where the trace interval left it out), /trace, and the
        run's end attributes."""
        t, front, mass = self.last
        if self.trace.t[-1] != t + self.scene.t0:
            self.trace.add(t, front, mass)
        self._write_trace(writer.file)
        writer.file.attrs.update({"steps": solver.steps, "end_reason": self.end_reason,
                                  "detached_particles_max": self.scene.edge.read()["detached_max"],
                                  "neighbour_builds": solver.grid.builds, "launches": solver.launches})

    def _write_trace(self, file) -> None:
        """The frontrheo.runfile contract (/trace/x_m: the leading edge or the column length,
        as ``[output] front`` says) and both front measures under /trace."""
        from frontrheo.runfile import RunFile, write_contract

        case, g, trace = self.case, self.case.geometry, self.trace
        edge, volume = np.array(trace.edge), np.array(trace.volume)
        x_m = volume if case.output.front == "volume" else edge
        from_rest = g.inlet == "experiment"  # frontrheo.inertia's balance from rest at x0, t = 0
        run = RunFile(np.array(trace.t), x_m, g.height, g.width, g.pressure, g.tubes,
                      case.fluid.contract(), case.generator, __version__,
                      x0_m=self.scene.x0 if from_rest else 0.0,
                      front_model="inertia" if from_rest else "quasi-steady")
        write_contract(file, run)
        file.create_dataset("trace/x_volume_m", data=volume)
        file.create_dataset("trace/x_edge_m", data=edge)


class FrontTrace:
    """The front of a channel run as sampled for /trace: the time on the lumped model's clock
    (the solver's plus ``t0``), the leading edge, and the column length of the liquid that has
    left the inlet buffer (fluid mass ``m_fluid`` less the buffer's, times ``to_column``,
    1/(ρ0 × the cross-section))."""

    def __init__(self, t0: float, m_fluid: float, to_column: float):
        self.t0, self.m_fluid, self.to_column = t0, m_fluid, to_column
        self.t, self.edge, self.volume = [], [], []

    def add(self, t: float, front: float, buffer_mass: float) -> None:
        self.t.append(t + self.t0)
        self.edge.append(front)
        self.volume.append((self.m_fluid - buffer_mass) * self.to_column)
