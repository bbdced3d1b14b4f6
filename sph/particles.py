"""Particle types and the plain-numpy particle set a scene hands to the solver.

Only :class:`ParticleType` values are stored in the Taichi ``type`` field; everything else here
is numpy, so scenes can be built and inspected without Taichi.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class ParticleType(enum.IntEnum):
    """What a particle is. Stored as ``int32`` in the solver.

    FLUID particles are integrated; WALL particles are fixed and carry the generalised wall
    boundary condition of Adami et al. (2012); INLET is reserved for the pressure-inlet
    boundary of the microchannel scene (a wall-like particle whose pressure is imposed).
    """

    FLUID = 0
    WALL = 1
    INLET = 2


#: number of particle types, the size of the per-type-pair tables in the solver
N_TYPES = len(ParticleType)


@dataclass(frozen=True)
class ParticleSet:
    """Initial particles of a scene (SI units).

    Attributes
    ----------
    x : (N, d) float64 array, positions [m]
    v : (N, d) float64 array, velocities [m/s] (for walls: the prescribed wall velocity)
    kind : (N,) int32 array of :class:`ParticleType` values
    mass : (N,) float64 array [kg, or kg/m in 2D]
    wall_offset : (N, d) float64 array, from a wall particle to the nearest point of its wall's
        surface [m] (sph.walls): its depth and the wall's inward normal; 0 for fluid and for
        walls built without it
    """

    x: np.ndarray
    v: np.ndarray
    kind: np.ndarray
    mass: np.ndarray
    wall_offset: np.ndarray | None = None

    def __post_init__(self):
        n, d = self.x.shape
        if d not in (2, 3):
            raise ValueError(f"positions must be 2D or 3D, got {d} columns")
        if self.wall_offset is None:
            object.__setattr__(self, "wall_offset", np.zeros((n, d)))  # frozen: set once, here
        if (self.v.shape != (n, d) or self.kind.shape != (n,) or self.mass.shape != (n,)
                or self.wall_offset.shape != (n, d)):
            raise ValueError("x, v, kind, mass and wall_offset must describe the same particles")

    @property
    def dim(self) -> int:
        return self.x.shape[1]

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def count(self, kind: ParticleType) -> int:
        return int(np.count_nonzero(self.kind == kind))

    @staticmethod
    def concatenate(*parts: "ParticleSet") -> "ParticleSet":
        return ParticleSet(
            x=np.concatenate([p.x for p in parts]),
            v=np.concatenate([p.v for p in parts]),
            kind=np.concatenate([p.kind for p in parts]).astype(np.int32),
            mass=np.concatenate([p.mass for p in parts]),
            wall_offset=np.concatenate([p.wall_offset for p in parts]),
        )

    def subset(self, keep: np.ndarray) -> "ParticleSet":
        """The particles where ``keep`` (a boolean mask) is true."""
        return ParticleSet(self.x[keep], self.v[keep], self.kind[keep], self.mass[keep], self.wall_offset[keep])


def lattice(lower, upper, spacing: float) -> np.ndarray:
    """Cell-centred cubic (square in 2D) lattice filling the box [lower, upper].

    Points sit at ``lower + (k + 1/2) spacing`` so that a box of edge ``n * spacing`` holds
    exactly ``n`` points per axis and its particle volume equals the box volume.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    counts = np.maximum(np.round((upper - lower) / spacing).astype(int), 1)
    axes = [lower[a] + (np.arange(counts[a]) + 0.5) * spacing for a in range(lower.size)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def make_particles(x: np.ndarray, kind: ParticleType, mass: float) -> ParticleSet:
    """Particles of one kind and one mass, at rest."""
    n = x.shape[0]
    return ParticleSet(
        x=np.asarray(x, float),
        v=np.zeros_like(x, dtype=float),
        kind=np.full(n, int(kind), np.int32),
        mass=np.full(n, float(mass)),
    )
