"""Wang et al. (PCCP 2020) pair potential for cohesion (thesis Eq. 4.1–4.2, PHYSICS.md).

    Φ(r) = ε α [(σ/r)² − 1] [(r_c/r)² − 1]²   for r ≤ r_c, 0 beyond,
    α = 2 (r_c/σ)² [3 / (2((r_c/σ)² − 1))]³,   r_c = 2.5 σ,

so that the well depth is exactly −ε and Φ and Φ' vanish at r_c. The force on i from j is

    F_ij = −Φ'(r) r_ij / r = 2 s² dΦ/ds · r_ij,   s = 1/r²,
    dΦ/ds = ε α [σ² (r_c² s − 1)² + 2 r_c² (σ² s − 1)(r_c² s − 1)],

which needs no square root. ε is an energy [J] in 3D and an energy per unit depth [J/m] in 2D.

Choice of σ. The thesis puts σ = ds (the particle spacing). On the initial lattice this makes
the nearest neighbours repel: the pair virial pressure of the bulk is +12.2 ε/ds² (2D) and
+6.9 ε/ds³ (3D), 16·R/ds (2D) times the Laplace pressure it is meant to produce, so the EOS
must carry a large negative pressure to hold the bulk together and the Laplace pressure read
off the interior depends on droplet size and resolution. Here σ is chosen so that the bulk
pair virial vanishes on the initial lattice (:func:`zero_virial_sigma`: σ = 0.888 ds in 2D,
0.940 ds in 3D); the potential then acts only at the surface, as a surface tension should.
"""

import functools
import itertools

import numpy as np
import taichi as ti
from scipy.optimize import brentq

CUTOFF_RATIO = 2.5  # r_c / σ


def well_coefficient(rc_over_sigma: float = CUTOFF_RATIO) -> float:
    """α of Eq. 4.2: makes min Φ = −ε."""
    k2 = rc_over_sigma**2
    return 2.0 * k2 * (3.0 / (2.0 * (k2 - 1.0))) ** 3


def potential(r, epsilon: float, sigma: float, rc_over_sigma: float = CUTOFF_RATIO):
    """Φ(r) [J, or J/m in 2D]."""
    r = np.asarray(r, float)
    rc = rc_over_sigma * sigma
    phi = epsilon * well_coefficient(rc_over_sigma) * ((sigma / r) ** 2 - 1) * ((rc / r) ** 2 - 1) ** 2
    return np.where(r <= rc, phi, 0.0)


def force_factor(r, epsilon: float, sigma: float, rc_over_sigma: float = CUTOFF_RATIO):
    """f(r) with F_ij = f(r) r_ij [N/m, or N/m² in 2D]; positive means repulsion."""
    r = np.asarray(r, float)
    rc = rc_over_sigma * sigma
    s = 1.0 / r**2
    dphi_ds = epsilon * well_coefficient(rc_over_sigma) * (
        sigma**2 * (rc**2 * s - 1) ** 2 + 2 * rc**2 * (sigma**2 * s - 1) * (rc**2 * s - 1))
    return np.where(r <= rc, 2.0 * s**2 * dphi_ds, 0.0)


def _lattice_offsets(dim: int, reach: int = 4) -> np.ndarray:
    pts = np.array(list(itertools.product(range(-reach, reach + 1), repeat=dim)), float)
    return pts[np.any(pts != 0, axis=1)]


def lattice_virial(sigma_over_ds: float, dim: int) -> float:
    """Bulk pair virial pressure on the cubic lattice, in units of ε/dsᵈ:
    P_v = (1/(2 d V)) Σ_j r_ij·F_ij with V = dsᵈ."""
    pts = _lattice_offsets(dim)
    r = np.linalg.norm(pts, axis=1)
    return float(np.sum(r**2 * force_factor(r, 1.0, sigma_over_ds)) / (2 * dim))


@functools.lru_cache(maxsize=None)
def zero_virial_sigma(dim: int) -> float:
    """σ/ds for which the bulk pair virial of the initial lattice vanishes."""
    return float(brentq(lambda s: lattice_virial(s, dim), 0.8, 1.0, xtol=1e-12))


def broken_bond_tension(sigma_over_ds: float, dim: int) -> float:
    """Surface energy of a lattice cut by a plane, in units of ε/ds^(d−1):
    γ_bb = −(1/2) Σ_{j: z_j > 0} Φ(r_j) z_j / ds. A first guess for the calibration only;
    the real value comes from the Laplace pressure of a relaxed droplet (sph.calibration)."""
    pts = _lattice_offsets(dim)
    r = np.linalg.norm(pts, axis=1)
    up = pts[:, -1] > 0
    return float(-0.5 * np.sum(potential(r[up], 1.0, sigma_over_ds) * pts[up, -1]))


@ti.data_oriented
class WangPotential:
    """The force factor for Taichi code; σ and r_c are compile-time constants, ε per type
    pair lives in the solver's table so that wetting can be added per pair later."""

    def __init__(self, sigma: float, rc_over_sigma: float = CUTOFF_RATIO):
        self.sigma = float(sigma)
        self.rc = float(rc_over_sigma * sigma)
        self.rc2 = self.rc**2
        self.alpha = well_coefficient(rc_over_sigma)

    @ti.func
    def force_factor(self, r2, epsilon):
        """f with F_ij = f r_ij for |r_ij|² = r2 ≤ r_c², zero beyond."""
        s = 1.0 / r2
        a = self.rc2 * s - 1.0
        b = self.sigma * self.sigma * s - 1.0
        f = 2.0 * s * s * epsilon * self.alpha * (self.sigma * self.sigma * a * a + 2.0 * self.rc2 * b * a)
        return f if r2 <= self.rc2 else 0.0
