"""A short-range guard of the channel's wall planes for free-surface particles at the contact line.

The Adami wall (sph.walls) holds the fluid by the pressure it extrapolates from it. At the
moving contact line of a front without resolved surface tension, fluid particles have a
summation-density deficit (missing neighbours), so their pressure — and the wall's — is
clamped at zero (sph.eos, free surface) and nothing stops them drifting into the wall. Fluid
particles closer than d0 = ds/2 to a wall plane (where the lattice puts the first row, so a
row at rest feels nothing) get a normal acceleration away from it,

    a_n = A (1 − d/d0)²,    A = max(200 U², 0.02 c0²) / d0,

whose work over d0 (A d0/3) stops a particle arriving at 8 times the reference speed U, and
which outweighs four times the pressure gradient of a 1 % density error over a spacing
(0.01 c0²/ds per unit mass) — the push a stiff fluid (large c0, slow flow: the viscous
power-law case) gives a contact-line particle. It touches the wall row where it is pressed
closer than d0 (150–400 particles in the shipped runs, weakly); the count is reported
(``guard_particles``).
"""
import taichi as ti

from .particles import ParticleType

REACH = 0.5
#: guard strength in units of U²/d0
STRENGTH = 200.0
#: guard strength in units of c0²/d0
PRESSURE_STRENGTH = 0.02


@ti.data_oriented
class WallGuard:
    """Planes: axis 1 at 0 and ``upper[0]`` (2D), and axis 2 at 0 and ``upper[1]`` (3D)."""

    def __init__(self, fields, spacing: float, cross: tuple, speed: float, sound_speed: float = 0.0):
        self.f = fields
        self.dim = fields.dim
        self.d0 = REACH * float(spacing)
        self.A = max(STRENGTH * float(speed) ** 2, PRESSURE_STRENGTH * float(sound_speed) ** 2) / self.d0
        self.upper = ti.Vector([0.0] + [float(c) for c in cross])
        self.active = ti.field(float, ())

    @ti.kernel
    def apply(self):
        self.active[None] = 0.0
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                x = self.f.x[i]
                hit = 0.0
                for a in ti.static(range(1, self.dim)):
                    lo = x[a]
                    hi = self.upper[a] - x[a]
                    if lo < self.d0:
                        q = 1.0 - ti.max(lo, 0.0) / self.d0
                        self.f.a[i][a] += self.A * q * q
                        hit = 1.0
                    if hi < self.d0:
                        q = 1.0 - ti.max(hi, 0.0) / self.d0
                        self.f.a[i][a] -= self.A * q * q
                        hit = 1.0
                self.active[None] += hit

    def count(self) -> int:
        return int(self.active[None])


@ti.data_oriented
class ContactLineSlip:
    """Free slip at the moving contact line.

    A no-slip wall pins the contact line of a front without resolved surface tension: the
    wall row of fluid never advances, and the liquid ahead of it is drawn out into a tongue
    whose lead grows with time (measured: 1 mm behind a 3 mm front, b = 300 µm). A real
    contact line moves by slip over molecular lengths (the Huh–Scriven paradox). Here the
    wall particles within ``reach`` (one kernel support) of the contact line whose fluid
    neighbours are at a free surface — kernel-weighted mean surface indicator above
    ``threshold`` (sph.solver) — get the free-slip ghost velocity (axial component +v̂_x instead of −β v̂_x, sph.walls),
    as the buffer walls do. The slip region is ~2h long, so the channel's resistance
    changes by ~2h/x (< 2 % beyond 2 mm at ds = 15 µm).
    """

    def __init__(self, fields, grid, kernel, threshold: float = 0.2, reach: float = 0.0):
        self.f = fields
        self.grid = grid
        self.kernel = kernel
        self.threshold = float(threshold)
        self.reach = float(reach)
        self.acc_t = ti.types.struct(w=float, sw=float)
        self.active = ti.field(float, ())

    @ti.func
    def _gather(self, i, j, r, r2, acc: ti.template()):
        if self.f.kind[j] == ParticleType.FLUID:
            w = self.kernel.value(ti.sqrt(r2))
            acc.w += w
            acc.sw += w * self.f.surface[j]

    @ti.kernel
    def _apply(self, x_min: float, x_max: float):
        self.active[None] = 0.0
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.WALL and self.f.x[i][0] >= x_min and self.f.x[i][0] <= x_max:
                acc = self.acc_t(w=0.0, sw=0.0)
                self.grid.for_each_neighbour(i, self._gather, acc)
                if acc.w > 0.0 and acc.sw > self.threshold * acc.w:
                    self.f.v_seen[i][0] = -self.f.v_seen[i][0] / self.f.ghost_factor[i]
                    self.active[None] += 1.0

    def count(self) -> int:
        return int(self.active[None])

    def apply(self, contact_line: float) -> None:
        """Free slip on the wall particles within ``reach`` of the contact line (the wall
        row's leading edge, sph.front) [m] whose fluid is at a free surface."""
        self._apply(max(contact_line - self.reach, 0.0), contact_line + self.reach)
