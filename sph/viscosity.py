"""Viscosity: the per-particle viscosity model and the Lo–Shao/Morris laminar term.

Laminar viscous acceleration (thesis Eq. 2.64 with η² = 0.01 h², PHYSICS.md; Lo & Shao 2002,
Morris et al. 1997), with the pair viscosity ν_ij = (ν_i + ν_j)/2 so that a per-particle ν
(shear-thinning fluids) drops in without changing the term:

    (dv/dt)_i = Σ_j m_j 4 ν_ij (r_ij·∇_i W_ij) / ((ρ_i + ρ_j)(r_ij² + 0.01 h²)) v_ij.

For uniform ν this is exactly the PHYSICS.md form. It is the Brookshaw/Morris Laplacian
estimate, the same in 2D and 3D.

The model sets ν_i each step. :class:`Newtonian` gives ν_i = μ/ρ_i; a power law
(μ = K γ̇ⁿ⁻¹ from the particle shear rate) is the next drop-in with the same ``update``.
"""

import taichi as ti

from .particles import ParticleType


@ti.data_oriented
class Newtonian:
    """Constant dynamic viscosity μ [Pa·s]."""

    def __init__(self, fields, mu: float):
        self.f = fields
        self.mu = float(mu)

    @ti.kernel
    def update(self):
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                self.f.nu[i] = self.mu / self.f.rho[i]


@ti.func
def laminar_term(m_j, nu_i, nu_j, rho_i, rho_j, r, r2, grad_w, v_ij, eta2):
    """One neighbour's viscous acceleration contribution [m/s²] (Lo & Shao / Morris)."""
    return m_j * 2.0 * (nu_i + nu_j) * r.dot(grad_w) / ((rho_i + rho_j) * (r2 + eta2)) * v_ij
