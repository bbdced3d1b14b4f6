"""What a case will take, estimated before anything large is allocated (``sph run``): its
particles, the solver's memory and the snapshots' disk space, refused above a sane bound or
above what the machine has, and its time steps, refused above a sane bound; each with the
estimate in the message.

The particle count is first bounded by the lattice sites of the scene's box (every particle
lies in the neighbour grid's box, sph.scenes.base.Domain), which costs nothing. Only where
that bound is too large are the particles built (numpy arrays, a tenth of the solver's
memory) and counted, so that a drop in a large empty box is not refused for its box.
"""
from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from .errors import CaseError
from .solver_config import SKIN, max_neighbours

#: the most particles a run may have: 50 times the largest benchmark (3D, 1 M, on a GPU)
MAX_PARTICLES = 50_000_000
#: the most particle snapshots a run may write
MAX_SNAPSHOTS = 100_000
#: the most time steps a run may take (the shipped power-law channel takes 2.3e5)
MAX_STEPS = 1e8
#: the share of the machine's available memory a run may take
MEMORY_SHARE = 0.8
#: per particle, beside its neighbour list (int32 words): the solver's vectors and scalars
#: (sph.fields, sph.neighbours, the surface force; measured: 780 B in 2D and 2.6 KB in 3D at
#: h = 1.8 ds, f64, which these reproduce within 2 %) and its integer words
FIELD_VECTORS, FIELD_SCALARS, FIELD_INTS = 12, 20, 8
#: float64 words per lattice site and axis while a scene builds its particles (positions,
#: velocities, wall offsets, masks and the concatenation's copies)
BUILD_WORDS = 8
#: float32 words per particle and axis (x, v) plus two (ρ, p) in a snapshot (sph.output)
SNAPSHOT_WORDS = (2, 2)


@dataclass(frozen=True)
class Estimate:
    """Particles (``exact`` False: an upper bound from the scene's box), the solver's memory
    and the snapshots' disk space [bytes]."""

    particles: float
    exact: bool
    memory: float
    disk: float
    snapshots: int


def bytes_per_particle(dim: int, h_ratio: float, precision: str) -> float:
    """The solver's memory per particle [bytes]: its neighbour list and fields."""
    real = 8 if precision == "f64" else 4
    ints = max_neighbours(h_ratio * (1 + SKIN), dim) + FIELD_INTS
    return 4 * ints + real * (FIELD_VECTORS * dim + FIELD_SCALARS)


def available_memory() -> float:
    """The memory this machine has available now [bytes] (Linux: MemAvailable), else its
    physical memory, else infinity where neither can be read."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return math.inf


def check_resources(case, source: str, output, arch: str = "cpu") -> Estimate:
    """Refuse ``case`` (read from ``source``, writing ``output``) with a :class:`CaseError`
    where its particles exceed :data:`MAX_PARTICLES`, the solver's memory the machine's
    available memory (on a CPU; a GPU's own is Taichi's to check), its snapshots
    :data:`MAX_SNAPSHOTS` or the free disk space; return the estimate otherwise."""
    try:
        scene = _scene(case)
        snapshots = _snapshots(case, scene)
        if snapshots > MAX_SNAPSHOTS:
            raise CaseError(f"{source}: about {snapshots:.3g} particle snapshots (every {_interval(case, scene):g} s), "
                            f"more than the {MAX_SNAPSHOTS} a run may write: raise snapshot_interval (or lower frame_rate)")
        host = available_memory() * MEMORY_SHARE
        limits = (host if arch == "cpu" else math.inf, shutil.disk_usage(Path(output).resolve().parent).free)
        per = bytes_per_particle(case.dimension, case.solver.h_ratio, case.solver.precision)
        snap = 4 * (SNAPSHOT_WORDS[0] * case.dimension + SNAPSHOT_WORDS[1]) * snapshots
        sites = _box_sites(scene.domain(), case.spacing)
        estimate = Estimate(sites, False, sites * per, sites * snap, snapshots)
        if _excess(estimate, limits) is None:
            return estimate
        build = sites * BUILD_WORDS * 8 * case.dimension
        if build > host:
            raise CaseError(f"{source}: spacing {case.spacing:g} m: {_describe(estimate)}; building them "
                            f"alone would take {_size(build)}, more than the {_size(host)} available")
        n = scene.particles().n
    except ValueError as exc:  # a scene that refuses the case's values
        if isinstance(exc, CaseError):
            raise
        raise CaseError(f"{source}: {exc}") from None
    estimate = Estimate(n, True, n * per, n * snap, snapshots)
    excess = _excess(estimate, limits)
    if excess is not None:
        raise CaseError(f"{source}: spacing {case.spacing:g} m: {_describe(estimate)}: {excess}")
    return estimate


def check_steps(source: str, end_time: float, cfl: float, h: float, c0: float) -> float:
    """The fewest time steps of a run to ``end_time`` [s] (the acoustic limit Δt ≤ cfl h/c0;
    viscosity and surface tension only shorten Δt), or a :class:`CaseError` above
    :data:`MAX_STEPS`."""
    dt = cfl * h / c0
    steps = end_time / dt
    if steps > MAX_STEPS:
        raise CaseError(f"{source}: at least {steps:.3g} time steps (Δt ≤ cfl h/c0 = {dt:.3g} s to end_time "
                        f"{end_time:g} s), more than the {MAX_STEPS:.3g} a run may take: shorten end_time")
    return steps


def _scene(case):
    from .scenes.registry import SCENES

    if case.scene == "channel":
        return SCENES["channel"].of_case(case)
    return SCENES[case.scene](case.scene_params, case.dimension, case.spacing, case.fluid, case.solver.h_ratio)


def _interval(case, scene) -> float:
    """Time between snapshots [s] (the channel's default: SNAPSHOTS over its expected run)."""
    if case.scene != "channel":
        return case.output.snapshot_interval
    from .channel.simulation import SNAPSHOTS

    return case.output.snapshot_interval or (scene.t_end - scene.t0) / SNAPSHOTS


def _snapshots(case, scene) -> int:
    """Snapshots of the expected run: one per interval, the first and the last; and a channel
    run's particle frames (counted as snapshots: an upper bound of their disk)."""
    span = case.end_time if case.scene != "channel" else scene.t_end - scene.t0
    frames = 0
    if case.scene == "channel" and case.output.frame_rate:
        frames = int(math.floor(span * case.output.frame_rate + 1e-9)) + 1
    return int(math.floor(span / _interval(case, scene) + 1e-9)) + 2 + frames


def _box_sites(domain, spacing: float) -> float:
    """Lattice sites of the scene's box: at least the number of its particles."""
    per_axis = ((hi - lo) / spacing for lo, hi in zip(domain.lower, domain.upper))
    return math.prod(max(float(math.ceil(r)) if math.isfinite(r) else math.inf, 1.0) for r in per_axis)


def _excess(e: Estimate, limits: tuple[float, float]) -> str | None:
    memory, disk = limits
    if e.particles > MAX_PARTICLES:
        return f"more than the {MAX_PARTICLES:.3g} particles a run may have"
    if e.memory > memory:
        return f"more memory than the {_size(memory)} this machine has available"
    if e.disk > disk:
        return f"more than the {_size(disk)} free on the output's disk for {e.snapshots} snapshots"
    return None


def _describe(e: Estimate) -> str:
    count = f"{e.particles:.3g}" if e.exact else f"up to {e.particles:.3g}"
    return (f"{count} particles, needing {_size(e.memory)} of memory and {_size(e.disk)} for "
            f"{e.snapshots} snapshots")


def _size(n: float) -> str:
    for unit, k in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{n / 2**10:.3g} KiB"
