"""Cell-linked neighbour search on a uniform grid (thesis §3.2, Algorithm 2).

Each step the particles are counting-sorted by cell and *reordered in memory*, so that

* the particles of cell c occupy the slots [start[c], start[c+1]);
* cells are numbered x-fastest, so the 2·reach+1 cells of a row around a particle are one
  contiguous slot range: the scan is 2·reach+1 ranges in 2D, (2·reach+1)² in 3D (per-cell
  ranges along a periodic x);
* neighbours are close in memory, which is what makes the loops fast on a CPU cache.

Cells are at least (support + skin)/reach wide (reach = 2: cells of half the list radius, so
the scanned block is 2.5 radii wide instead of 3; 1.7× fewer candidates in 3D). The scan stores
the particles within support + skin of each particle in a fixed-width list (a Verlet list): all
of them for a fluid particle, the fluid ones only for a wall particle, which is fixed and gathers
from the fluid alone (sph.walls; a wall with no fluid near it has an empty list, which makes the
empty stretches of a channel's walls cost nothing);
density, wall and force loops visit the list and skip the pairs beyond the support. Sort, reorder
and scan are redone only when some particle has moved more than skin/2 since the last build —
every ~5–10 steps in the shipped scenes — which halves the cost of a step. The displacement from
the build positions ``x_build`` is measured by the drift (sph.integrator).

Counting is parallel (atomic). On a CPU the prefix sum and the placement are serial so the
order — and hence every floating-point sum — is deterministic (0.3 ms for 10 K particles). On a
GPU a serial loop is one thread's, a round trip to global memory per iteration, so there the
prefix sum is Taichi's parallel one and each particle takes its slot from an atomic cursor of
its cell: the order within a cell, and so the order of the sums, may change from run to run.
Particles outside the grid box are clamped
into the border cells, which keeps the search exact (it only costs extra distance checks);
leaving the fluid region is detected by :mod:`sph.integrator`.
"""
import math
from collections.abc import Callable

import numpy as np
import taichi as ti

from .fields import on_cpu
from .particles import ParticleType


@ti.data_oriented
class CellGrid:
    """Uniform grid over the box [lower, upper] with cells ≥ ``support`` wide.

    Parameters
    ----------
    fields : sph.fields.ParticleFields
    lower, upper : sequences of d floats [m], the box
    support : kernel support radius 2h [m]
    periodic : d booleans; periodic axes wrap with period upper − lower and need
        ≥ 2·reach + 1 cells
    max_neighbours : width of the neighbour list; overflowing it is an error
    skin : list radius beyond the support [m] (0: rebuild every step)
    reach : cells scanned on each side (cell width ≥ (support + skin) / reach)
    by_column : store the lists column by column (slot k of every particle together), so that
        the threads of a GPU warp, one particle each, read adjacent words; row by row (each
        particle's list together, what a CPU core walks) otherwise. None: by the backend
    """

    def __init__(self, fields, lower, upper, support: float, periodic, max_neighbours: int,
                 skin: float = 0.0, reach: int = 2, by_column: bool | None = None):
        self.fields = fields
        self.dim = fields.dim
        self.n = fields.n
        self.support2 = float(support) ** 2
        self.list2 = float(support + skin) ** 2
        self.half_skin2 = (0.5 * float(skin)) ** 2
        self.builds = 0
        self._fresh = False
        self.lower = tuple(float(v) for v in lower)
        self.length = tuple(float(u) - float(l) for l, u in zip(lower, upper))
        self.periodic = tuple(bool(p) for p in periodic)
        self.reach = int(reach)
        self.max_neighbours = int(max_neighbours)
        cell = float(support + skin) / self.reach
        counts = []
        for axis in range(self.dim):
            if self.periodic[axis]:
                c = int(math.floor(self.length[axis] / cell))
                if c < 2 * self.reach + 1:
                    raise ValueError(f"periodic axis {axis} is shorter than "
                                     f"{(2 * self.reach + 1) / self.reach:g} kernel supports")
            else:
                c = max(int(math.ceil(self.length[axis] / cell)), 1)
            counts.append(c)
        self.counts = tuple(counts)
        # periodic: the period split evenly (width ≥ cell); otherwise exactly ``cell``
        self.width = tuple(self.length[a] / self.counts[a] if self.periodic[a] else cell
                           for a in range(self.dim))
        self.n_cells = int(np.prod(self.counts))
        self.cell_of = ti.field(ti.i32, self.n)
        self.count = ti.field(ti.i32, self.n_cells)
        self.start = ti.field(ti.i32, self.n_cells + 1)
        self.cursor = ti.field(ti.i32, self.n_cells)
        self.order = ti.field(ti.i32, self.n)
        self.n_neighbours = ti.field(ti.i32, self.n)
        self.by_column = not on_cpu() if by_column is None else bool(by_column)
        self.neighbours = ti.field(ti.i32)  # [i, k]: the k-th listed neighbour of i
        if self.by_column:
            ti.root.dense(ti.j, self.max_neighbours).dense(ti.i, self.n).place(self.neighbours)
        else:
            ti.root.dense(ti.ij, (self.n, self.max_neighbours)).place(self.neighbours)
        self.overflow = ti.field(ti.i32, ())
        self.x_build = ti.Vector.field(self.dim, float, self.n)
        self.n_rows = (2 * self.reach + 1) ** (self.dim - 1)
        #: the parallel prefix sum of a GPU (module docstring); None on a CPU
        self.prefix_sum = None if on_cpu() else ti.algorithms.PrefixSumExecutor(self.n_cells)

    # ------------------------------------------------------------------ sorting
    @ti.func
    def cell_coords(self, x):
        c = ti.Vector([0] * self.dim)
        for a in ti.static(range(self.dim)):
            k = ti.cast(ti.floor((x[a] - self.lower[a]) / self.width[a]), ti.i32)
            c[a] = ti.min(ti.max(k, 0), self.counts[a] - 1)
        return c

    @ti.func
    def linear(self, c):
        idx = c[self.dim - 1]
        for a in ti.static(range(self.dim - 2, -1, -1)):
            idx = idx * self.counts[a] + c[a]
        return idx

    @ti.kernel
    def _count(self):
        ti.loop_config(serialize=self.fields.serial)
        for c in range(self.n_cells):
            self.count[c] = 0
        ti.loop_config(serialize=self.fields.serial)
        for i in range(self.n):
            c = self.linear(self.cell_coords(self.fields.x[i]))
            self.cell_of[i] = c
            ti.atomic_add(self.count[c], 1)

    @ti.kernel
    def _place(self):
        ti.loop_config(serialize=True)
        for c in range(self.n_cells):
            self.start[c + 1] = self.start[c] + self.count[c]
            self.cursor[c] = self.start[c]
        ti.loop_config(serialize=True)
        for i in range(self.n):
            c = self.cell_of[i]
            self.order[self.cursor[c]] = i
            self.cursor[c] += 1

    @ti.kernel
    def _shift_counts(self):
        self.start[0] = 0
        for c in range(self.n_cells):
            self.start[c + 1] = self.count[c]

    @ti.kernel
    def _place_in_parallel(self):
        """The placement after the inclusive prefix sum of start[0:n_cells] (the counts shifted
        by one), from an atomic cursor per cell."""
        last = self.n_cells - 1
        self.start[last + 1] = self.start[last] + self.count[last]
        for c in range(self.n_cells):
            self.cursor[c] = self.start[c]
        for i in range(self.n):
            self.order[ti.atomic_add(self.cursor[self.cell_of[i]], 1)] = i

    def _placement(self) -> None:
        """Each particle's place in the cell order: serial on the CPU, from a parallel prefix
        sum elsewhere."""
        if self.prefix_sum is None:
            self._place()
        else:
            self._shift_counts()
            self.prefix_sum.run(self.start)
            self._place_in_parallel()

    def sort(self) -> None:
        """Counting sort by cell and reorder the particle fields accordingly."""
        self._count()
        self._placement()
        self.fields.permute(self.order)

    # ------------------------------------------------------------------ search
    @ti.func
    def separation(self, xi, xj):
        """r_ij = x_i − x_j, minimum image along periodic axes."""
        r = xi - xj
        for a in ti.static(range(self.dim)):
            if ti.static(self.periodic[a]):
                r[a] -= self.length[a] * ti.round(r[a] / self.length[a])
        return r

    @ti.func
    def _scan(self, i, xi, fluid_only, first, last, count):
        for j in range(first, last):
            r = self.separation(xi, self.fields.x[j])
            if r.dot(r) < self.list2 and j != i and (not fluid_only or self.fields.kind[j] == ParticleType.FLUID):
                if count < self.max_neighbours:
                    self.neighbours[i, count] = j
                count += 1
        return count

    @ti.kernel
    def _build(self):
        self.overflow[None] = 0
        span = 2 * self.reach + 1
        for i in range(self.n):
            xi = self.fields.x[i]
            fluid_only = self.fields.kind[i] != ParticleType.FLUID
            c = self.cell_coords(xi)
            count = 0
            for row in range(self.n_rows):  # the rows of cells along x around c
                cc = c
                inside = True
                rest = row
                for a in ti.static(range(1, self.dim)):
                    k = c[a] + rest % span - self.reach
                    rest //= span
                    if ti.static(self.periodic[a]):
                        k = (k + self.counts[a]) % self.counts[a]
                    elif k < 0 or k >= self.counts[a]:
                        inside = False
                    cc[a] = k
                if inside:
                    if ti.static(self.periodic[0]):
                        for dx in range(-self.reach, self.reach + 1):
                            cc[0] = (c[0] + dx + self.counts[0]) % self.counts[0]
                            cell = self.linear(cc)
                            count = self._scan(i, xi, fluid_only, self.start[cell], self.start[cell + 1], count)
                    else:
                        cc[0] = ti.max(c[0] - self.reach, 0)
                        first = self.start[self.linear(cc)]
                        cc[0] = ti.min(c[0] + self.reach, self.counts[0] - 1)
                        last = self.start[self.linear(cc) + 1]
                        count = self._scan(i, xi, fluid_only, first, last, count)
            self.n_neighbours[i] = ti.min(count, self.max_neighbours)
            if count > self.max_neighbours:
                ti.atomic_max(self.overflow[None], count)

    @ti.kernel
    def _remember_positions(self):
        ti.loop_config(serialize=self.fields.serial)
        for i in range(self.n):
            self.x_build[i] = self.fields.x[i]

    def stale(self, moved2: float) -> bool:
        """Whether the lists need a rebuild: none built yet, no skin, or a particle moved more
        than skin/2 since the build (``moved2``: the largest squared displacement from
        ``x_build``)."""
        return not self._fresh or self.half_skin2 == 0.0 or not moved2 < self.half_skin2

    @ti.func
    def moved_too_far(self, moved2):
        """:meth:`stale` on the device, between launches' rebuilds (the lists exist by then;
        with no skin, any displacement is too far)."""
        return not moved2 < self.half_skin2

    def rebuild_parts(self) -> list[tuple[str, Callable[[], None]]]:
        """The parts of :meth:`update` in order, named, each to run (and time) on its own
        (pipelines/sph_channel_cost.py): the count by cell, the placement, the fields'
        reorder, the lists' build and the positions they were built at."""
        return [("count", self._count), ("place", self._placement),
                ("reorder", lambda: self.fields.permute(self.order)), ("build", self._build),
                ("positions", self._remember_positions)]

    def update(self) -> None:
        """Sort by cell, reorder the particle fields, and rebuild the neighbour lists."""
        self.sort()
        self._build()
        self._remember_positions()
        self._fresh = True
        self.builds += 1
        worst = int(self.overflow[None])
        if worst:
            raise OverflowError(f"a particle has {worst} neighbours, more than the list holds "
                                f"({self.max_neighbours}): the fluid is collapsing")

    @ti.func
    def for_each_neighbour(self, i, task: ti.template(), ret: ti.template()):
        """Call ``task(i, j, r_ij, |r_ij|², ret)`` for every listed j ≠ i: those within the
        support 2h and the few in the skin beyond it.

        No test of |r_ij| < 2h is made: every task weights its terms by W or ∇W, which are
        exactly zero beyond 2h (sph.kernels), so the skin pairs add zeros: the sums are the
        same up to round-off (without the branch the compiler may order them differently).
        Skipping them would cost more: whether a listed pair lies in the skin is
        unpredictable, and the mispredicted branch took 5–9 % of the density and force loops
        (2D, h = 1.3 ds). A task that counts pairs tests :meth:`within_support`."""
        xi = self.fields.x[i]
        for k in range(self.n_neighbours[i]):
            j = self.neighbours[i, k]
            r = self.separation(xi, self.fields.x[j])
            task(i, j, r, r.dot(r), ret)

    @ti.func
    def within_support(self, r2):
        return r2 < self.support2
