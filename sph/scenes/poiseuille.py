"""Start-up plane Poiseuille flow (Morris, Fox & Zhu 1997): fluid at rest between two fixed
plane walls (wall particles, Adami BC) normal to y, driven from t = 0 by a body force F along x,
periodic along x (and z in 3D). Series solution (docs/physics.md), y from the lower wall:

    u(y,t) = F y (d − y)/(2ν) − Σ_n 4 F d²/(ν π³ (2n+1)³) sin((2n+1)π y/d) e^{−(2n+1)² π² ν t/d²}

Keys ([poiseuille] table):
    gap = 1e-3          wall-to-wall distance d [m]
    body_force = 1e-4   F [m/s²]
    length = 0          periodic length along x (and z) [m]; 0: the shortest allowed, 3 supports
"""
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..particles import ParticleSet
from .base import WALL_LAYERS, Domain, Scene

SERIES_TERMS = 200


@dataclass(frozen=True)
class PoiseuilleParams:
    UNITS: ClassVar[dict[str, str]] = {"gap": "m", "body_force": "m_per_s2", "length": "m"}  # (scene_attributes)

    gap: float
    body_force: float
    length: float = 0.0

    def __post_init__(self):
        if not self.gap > 0:
            raise ValueError("gap must be positive")
        if self.length < 0:
            raise ValueError("length must be ≥ 0")


def poiseuille_velocity(y, t: float, gap: float, body_force: float, nu: float, terms: int = SERIES_TERMS):
    """u(y, t) [m/s] of start-up plane Poiseuille flow (Morris et al. 1997 series)."""
    y = np.asarray(y, float)
    u = body_force * y * (gap - y) / (2 * nu)
    for n in range(terms):
        k = 2 * n + 1
        u -= (4 * body_force * gap**2 / (nu * math.pi**3 * k**3)
              * np.sin(k * math.pi * y / gap) * math.exp(-(k**2) * math.pi**2 * nu * t / gap**2))
    return u


class Poiseuille(Scene):
    name = "poiseuille"
    Params = PoiseuilleParams
    free_surface = False

    def _length(self) -> float:
        ds = self.spacing
        shortest = 3.0 * 2.0 * self.h
        length = max(self.params.length, shortest)
        return math.ceil(length / ds - 1e-9) * ds

    def particles(self) -> ParticleSet:
        d, length = self.params.gap, self._length()
        lo = [0.0] * self.dim
        hi = [length] * self.dim
        hi[1] = d
        fluid = self.fluid_block(lo, hi)
        walls = self.wall_shell(lo, hi)
        # only the y faces are walls: drop the shell parts beyond the periodic faces
        keep = np.ones(walls.n, bool)
        for axis in range(self.dim):
            if axis != 1:
                keep &= (walls.x[:, axis] > 0) & (walls.x[:, axis] < length)
        walls = walls.subset(keep)
        return ParticleSet.concatenate(fluid, walls)

    def domain(self):
        length, t = self._length(), WALL_LAYERS * self.spacing
        lo = [0.0] * self.dim
        hi = [length] * self.dim
        lo[1], hi[1] = -t, self.params.gap + t
        periodic = tuple(axis != 1 for axis in range(self.dim))
        region_lo, region_hi = list(lo), list(hi)
        region_lo[1], region_hi[1] = 0.0, self.params.gap
        return Domain(tuple(lo), tuple(hi), periodic, tuple(region_lo), tuple(region_hi))

    def gravity(self):
        return (self.params.body_force,) + (0.0,) * (self.dim - 1)

    def reference_velocity(self, surface_tension):
        return self.params.body_force * self.params.gap**2 / (8 * self.fluid.kinematic_viscosity)
