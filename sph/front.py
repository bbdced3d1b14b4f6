"""The front's leading edge, every step (thesis §5.2.1: the furthest fluid particle along
the channel), made robust against droplets that detach ahead of the liquid.

Fluid particles are binned along x in slabs of two spacings from the inlet (x = 0) on.
The liquid connected to the bulk ends at the first empty slab; the front is the largest x
of the fluid particles before it plus half a spacing (a particle's volume reaches ds/2
beyond its centre, so a full channel of length L reads L). Particles beyond the empty slab
are counted as detached and ignored. At t = 0 the buffer ends at x = 0 and the front reads 0.
"""

import math

import taichi as ti

from .fields import read_small
from .particles import ParticleType

SLAB_SPACINGS = 2.0


@ti.data_oriented
class LeadingEdge:
    def __init__(self, fields, spacing: float, x_max: float, cross: tuple = ()):
        self.f = fields
        self.dim = fields.dim
        self.upper = ti.Vector([0.0] + [float(c) for c in cross] if cross else [0.0] * fields.dim)
        self.has_walls = bool(cross)
        self.spacing = float(spacing)
        self.slab = SLAB_SPACINGS * self.spacing
        self.n_slabs = int(math.ceil(x_max / self.slab)) + 2
        self.count = ti.field(ti.i32, self.n_slabs)
        self.out = ti.field(float, 4)  # 0 cut x, 1 max x before the cut, 2 detached count, 3 contact line

    @ti.kernel
    def _compute(self):
        ti.loop_config(serialize=self.f.serial)
        for k in range(self.n_slabs):
            self.count[k] = 0
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                x = self.f.x[i][0]
                if x >= 0.0:
                    k = ti.min(ti.cast(ti.floor(x / self.slab), ti.i32), self.n_slabs - 1)
                    ti.atomic_add(self.count[k], 1)
        self.out[0] = self.n_slabs * self.slab
        self.out[1] = -1e300
        self.out[2] = 0.0
        self.out[3] = -1e300
        ti.loop_config(serialize=True)
        for k in range(self.n_slabs):
            if self.count[k] == 0 and self.out[0] >= self.n_slabs * self.slab:
                self.out[0] = k * self.slab
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                x = self.f.x[i][0]
                if x < self.out[0]:
                    ti.atomic_max(self.out[1], x)
                    if ti.static(self.has_walls):
                        near = False
                        for a in ti.static(range(1, self.dim)):
                            y = self.f.x[i][a]
                            if y < self.spacing or self.upper[a] - y < self.spacing:
                                near = True
                        if near:
                            ti.atomic_max(self.out[3], x)
                else:
                    self.out[2] += 1.0

    def compute(self) -> tuple[float, int]:
        """(leading edge x [m], detached particle count); :attr:`contact_line` is then the
        leading edge of the wall row (fluid within one spacing of a wall plane)."""
        self._compute()
        out = read_small(self.out)
        self.contact_line = float(out[3]) + 0.5 * self.spacing
        return float(out[1]) + 0.5 * self.spacing, int(out[2])
