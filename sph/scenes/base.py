"""The scene interface: a scene builds the particles, the box, the body force, and may add
per-step boundary kernels and its own diagnostics to a solver."""
import math
from dataclasses import asdict, dataclass, replace
from typing import ClassVar

import numpy as np

from ..kernels import lattice_sum
from ..materials import Fluid
from ..particles import ParticleSet, ParticleType, lattice, make_particles

#: wall thickness in particle layers: covers the kernel support 2h = 3.6 ds
WALL_LAYERS = 4


@dataclass(frozen=True)
class Domain:
    """The neighbour-grid box [lower, upper] with its periodic axes, and the region the fluid
    must stay in (crossing its faces on a non-periodic axis is a wall leak)."""

    lower: tuple
    upper: tuple
    periodic: tuple
    region_lower: tuple
    region_upper: tuple


def scene_attributes(params) -> dict:
    """A scene's case keys as run.h5 attributes: ``scene_<key>_<unit>`` with the unit its
    ``Params`` class gives (``UNITS``), ``scene_<key>`` for a dimensionless key or a name."""
    units = getattr(params, "UNITS", {})
    return {f"scene_{k}_{units[k]}" if k in units else f"scene_{k}": v for k, v in asdict(params).items()}


class Scene:
    """Base class. Subclasses set ``name``, ``Params`` (a frozen dataclass of the scene's
    case-file keys), ``free_surface``, and implement the methods below."""

    name: ClassVar[str]
    Params: ClassVar[type]
    free_surface: ClassVar[bool]

    def __init__(self, params, dim: int, spacing: float, fluid: Fluid, h_ratio: float):
        self.params = params
        self.dim = dim
        self.spacing = spacing
        self.fluid = fluid
        self.h = h_ratio * spacing
        self.mass = fluid.density / lattice_sum(spacing, self.h, dim)

    # --- what the solver needs
    def particles(self) -> ParticleSet:
        raise NotImplementedError

    def domain(self) -> Domain:
        raise NotImplementedError

    def gravity(self) -> tuple:
        return (0.0,) * self.dim

    def reference_velocity(self, surface_tension: float) -> float:
        """Largest velocity expected [m/s]; c0 = 10 × this unless the case sets it."""
        raise NotImplementedError

    def calibration_radius(self) -> float | None:
        """Radius of curvature [m] at which to look up the surface-tension calibration (None:
        flat-interface limit)."""
        return None

    # --- optional additions
    def attach(self, solver) -> None:
        """Add to the solver's step (``solver.stages``, sph.stages) or change its viscosity
        model, before it is initialised. Default: nothing."""

    def diagnostics(self, solver) -> dict[str, float]:
        """Scene-specific diagnostics, one row per call. Default: none."""
        return {}

    # --- helpers for subclasses
    def fluid_block(self, lower, upper) -> ParticleSet:
        return make_particles(lattice(lower, upper, self.spacing), ParticleType.FLUID, self.mass)

    def wall_shell(self, inner_lower, inner_upper, open_axes=()) -> ParticleSet:
        """WALL_LAYERS of wall particles around the box [inner_lower, inner_upper]; faces in
        ``open_axes`` (tuples (axis, side) with side −1 or +1) are left open."""
        ds = self.spacing
        t = WALL_LAYERS * ds
        lo = np.asarray(inner_lower, float) - t
        hi = np.asarray(inner_upper, float) + t
        for axis, side in open_axes:
            if side < 0:
                lo[axis] = inner_lower[axis]
            else:
                hi[axis] = inner_upper[axis]
        x = lattice(lo, hi, ds)
        inside = np.all((x > np.asarray(inner_lower)) & (x < np.asarray(inner_upper)), axis=1)
        x = x[~inside]
        # to the wall surface: to the nearest point of the box (sph.walls)
        offset = np.clip(x, np.asarray(inner_lower), np.asarray(inner_upper)) - x
        walls = make_particles(x, ParticleType.WALL, self.mass)
        return replace(walls, wall_offset=offset)


def capillary_velocity(surface_tension: float, density: float, radius: float) -> float:
    """sqrt(γ/(ρ R)) [m/s], the velocity scale of surface-tension-driven flow."""
    return math.sqrt(max(surface_tension, 0.0) / (density * radius))
