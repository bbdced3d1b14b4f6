"""Run-wide diagnostics of the fluid, one row per call (SI units; J means J/m in 2D).

    kinetic_energy_J      Σ ½ m |v|²
    internal_energy_J     Σ m e(ρ)           (Tait, sph.eos)
    potential_energy_J    −Σ m g·x            (body force)
    density_error_mean    ⟨|ρ/ρ0 − 1|⟩ over bulk particles
    density_error_max     max |ρ/ρ0 − 1| over bulk particles
    pressure_mean_Pa, pressure_max_Pa   over all fluid particles
    neighbours_mean       mean count of neighbours within 2h of fluid particles

Bulk particles are those with surface indicator s_i < 0.1 (sph.solver): near a free surface
summation density is short by up to ~40 % for want of neighbours, not because the fluid is
compressed, so those particles say nothing about compressibility.
"""
import numpy as np
import taichi as ti

from .particles import ParticleType

SURFACE_THRESHOLD = 0.1

NAMES = ("kinetic_energy_J", "internal_energy_J", "potential_energy_J", "density_error_mean",
         "density_error_max", "pressure_mean_Pa", "pressure_max_Pa", "neighbours_mean")


@ti.data_oriented
class Diagnostics:
    def __init__(self, solver):
        self.f = solver.f
        self.grid = solver.grid
        self.eos = solver.eos
        self.g = ti.Vector(list(solver.config.gravity))
        self.block = 1024
        self.n_blocks = (self.f.n + self.block - 1) // self.block
        # sums: 0 KE, 1 internal, 2 potential, 3 Σ|Δρ| bulk, 4 n bulk, 5 Σp, 6 n fluid,
        # 7 Σ neighbours; maxima: 8 |Δρ| bulk, 9 p
        self.out = ti.field(float, 10)

    @ti.func
    def _count(self, i, j, r, r2, n: ti.template()):
        if self.grid.within_support(r2):
            n[0] += 1.0

    @ti.kernel
    def _reduce(self):
        for k in range(10):
            self.out[k] = 0.0 if k < 9 else -1e300
        for b in range(self.n_blocks):
            acc = ti.Vector([0.0] * 8)
            drho_max = 0.0
            p_max = -1e300
            for i in range(b * self.block, ti.min((b + 1) * self.block, self.f.n)):
                if self.f.kind[i] == ParticleType.FLUID:
                    m = self.f.mass[i]
                    v = self.f.v[i]
                    rho = self.f.rho[i]
                    acc[0] += 0.5 * m * v.dot(v)
                    acc[1] += m * self.eos.internal_energy(rho)
                    acc[2] -= m * self.g.dot(self.f.x[i])
                    if self.f.surface[i] < SURFACE_THRESHOLD:
                        d = ti.abs(rho / self.eos.rho0 - 1.0)
                        acc[3] += d
                        acc[4] += 1.0
                        drho_max = ti.max(drho_max, d)
                    acc[5] += self.f.p[i]
                    acc[6] += 1.0
                    n = ti.Vector([0.0])
                    self.grid.for_each_neighbour(i, self._count, n)
                    acc[7] += n[0]
                    p_max = ti.max(p_max, self.f.p[i])
            for k in ti.static(range(8)):
                ti.atomic_add(self.out[k], acc[k])
            ti.atomic_max(self.out[8], drho_max)
            ti.atomic_max(self.out[9], p_max)

    def compute(self) -> dict[str, float]:
        self._reduce()
        o = self.out.to_numpy()
        n_bulk = max(o[4], 1.0)
        n_fluid = max(o[6], 1.0)
        values = (o[0], o[1], o[2], o[3] / n_bulk if o[4] else np.nan,
                  o[8] if o[4] else np.nan, o[5] / n_fluid, o[9], o[7] / n_fluid)
        return dict(zip(NAMES, (float(v) for v in values)))
