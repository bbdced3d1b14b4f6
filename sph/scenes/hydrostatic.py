"""Hydrostatic column (Adami et al. 2012, §4.1): a liquid column of height H at rest under
gravity in an open tank of wall particles. Exact answer: p(z) = ρ0 g (H − z), v = 0.

Keys ([hydrostatic] table):
    height = 1e-3     H [m]
    width = 1e-3      tank inner width (and depth in 3D) [m]
    gravity = 9.81    g [m/s²], acting along −y (2D) or −z (3D)
"""
from dataclasses import dataclass
from typing import ClassVar

from ..particles import ParticleSet
from .base import WALL_LAYERS, Domain, Scene


@dataclass(frozen=True)
class HydrostaticParams:
    UNITS: ClassVar[dict[str, str]] = {"height": "m", "width": "m", "gravity": "m_per_s2"}  # (scene_attributes)

    height: float
    width: float
    gravity: float = 9.81

    def __post_init__(self):
        if not (self.height > 0 and self.width > 0):
            raise ValueError("height and width must be positive")
        if not self.gravity > 0:
            raise ValueError("gravity must be positive")


class Hydrostatic(Scene):
    name = "hydrostatic"
    Params = HydrostaticParams
    free_surface = True

    def _tank(self):
        """Inner box of the tank: side walls 1.5 H tall."""
        up = self.dim - 1
        hi = [self.params.width] * self.dim
        hi[up] = 1.5 * self.params.height
        return [0.0] * self.dim, hi

    def particles(self) -> ParticleSet:
        up = self.dim - 1
        lo, hi = self._tank()
        fluid_hi = list(hi)
        fluid_hi[up] = self.params.height
        return ParticleSet.concatenate(self.fluid_block(lo, fluid_hi),
                                       self.wall_shell(lo, hi, open_axes=[(up, +1)]))

    def domain(self):
        up = self.dim - 1
        t = WALL_LAYERS * self.spacing
        lo, hi = self._tank()
        grid_lo = tuple(v - t for v in lo)
        grid_hi = [v + t for v in hi]
        grid_hi[up] = 3.0 * self.params.height
        region_hi = list(hi)
        region_hi[up] = grid_hi[up]
        return Domain(grid_lo, tuple(grid_hi), (False,) * self.dim, tuple(lo), tuple(region_hi))

    def gravity(self):
        g = [0.0] * self.dim
        g[-1] = -self.params.gravity
        return tuple(g)

    def reference_velocity(self, surface_tension):
        return (2.0 * self.params.gravity * self.params.height) ** 0.5
