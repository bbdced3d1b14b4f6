"""Generalised wall boundary condition of Adami, Hu & Adams (J. Comput. Phys. 231, 2012).

Wall particles are fixed. Each step, before the forces, every wall particle w takes the
pressure, density, velocity and viscosity that make the wall hold the fluid:

    p_w = [ Σ_f p_f W_wf + (g − a_w) · Σ_f ρ_f r_wf W_wf ] / Σ_f W_wf        (Adami Eq. 27)
    ρ_w = ρ(p_w)   (inverse Tait EOS)
    ṽ_w = 2 v_w − Σ_f v_f W_wf / Σ_f W_wf                                   (no slip, Eq. 22–23)
    ν_w = Σ_f ν_f W_wf / Σ_f W_wf

with r_wf = x_w − x_f and f running over fluid neighbours. The hydrostatic term makes the wall
pressure exceed the fluid's by ρ g·r below a column, so a fluid at rest under gravity stays at
rest and does not sink into the wall. Walls are fixed here (a_w = 0). A wall particle without
fluid neighbours keeps p_w = 0, ρ_w = ρ0.

The velocity the viscous terms take for a neighbour j, ṽ_j for a wall and v_j for fluid, is
stored for every particle (``v_seen``: the fluid's own velocity copied here), so that the pair
loops read one field without branching on the particle type. A scene without wall particles
skips this pass; its pair loops read v (sph.fields ``seen_velocity``).
"""

import taichi as ti

from .particles import ParticleType


@ti.data_oriented
class AdamiWalls:
    def __init__(self, fields, grid, kernel, eos, gravity, fluid_nu: float):
        self.f = fields
        self.grid = grid
        self.kernel = kernel
        self.eos = eos
        self.g = ti.Vector(list(gravity))
        self.fluid_nu = float(fluid_nu)
        self.dim = fields.dim
        self.vec = ti.types.vector(self.dim, float)
        self.acc_t = ti.types.struct(sum_w=float, sum_pw=float, sum_rho_r_w=self.vec,
                                     sum_v_w=self.vec, sum_nu_w=float)

    @ti.func
    def _gather(self, i, j, r, r2, acc: ti.template()):
        if self.f.kind[j] == ParticleType.FLUID:
            w = self.kernel.value(ti.sqrt(r2))
            acc.sum_w += w
            acc.sum_pw += self.f.p[j] * w
            acc.sum_rho_r_w += self.f.rho[j] * w * r
            acc.sum_v_w += self.f.v[j] * w
            acc.sum_nu_w += self.f.nu[j] * w

    @ti.kernel
    def apply(self):
        for i in range(self.f.n):
            if self.f.kind[i] != ParticleType.FLUID:
                acc = self.acc_t(sum_w=0.0, sum_pw=0.0, sum_rho_r_w=self.vec(0.0), sum_v_w=self.vec(0.0), sum_nu_w=0.0)
                self.grid.for_each_neighbour(i, self._gather, acc)
                p = 0.0
                v_ghost = self.f.v[i]
                nu = self.fluid_nu
                if acc.sum_w > 0.0:
                    p = (acc.sum_pw + self.g.dot(acc.sum_rho_r_w)) / acc.sum_w
                    v_ghost = 2.0 * self.f.v[i] - acc.sum_v_w / acc.sum_w
                    nu = acc.sum_nu_w / acc.sum_w
                p = ti.max(p, self.eos.p_min)
                rho = self.eos.density(p)
                self.f.p[i] = p
                self.f.rho[i] = rho
                self.f.p_rho2[i] = p / (rho * rho)
                self.f.v_seen[i] = v_ghost
                self.f.nu[i] = nu
            else:
                self.f.v_seen[i] = self.f.v[i]
