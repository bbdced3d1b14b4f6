"""Surface-tension calibrations: pair-potential depth ε (thesis §4.2, Eq. 4.3–4.6), and the
(K, ℓ) of the continuum surface force (sph.surface_force; at the end of this module).

The pair potential (sph.pair_potential) with the bulk-virial-free σ produces a surface tension
proportional to ε. Dimensional analysis of the Kirkwood–Buff sum at particle number density
1/dsᵈ with σ ∝ ds and r_c ∝ ds gives

    γ = K ε / ds^(d−1)      (ε in J for 3D, J/m for 2D),

with K a pure number of the discretisation (h/ds, σ/ds, r_c/σ) — independent of the fluid, of
the droplet volume and, up to curvature and discreteness corrections, of the resolution.
K is measured with Laplace's law on relaxed droplets (γ = R ΔP in 2D, R ΔP/2 in 3D, ΔP the
mechanical interior pressure; sph.scenes.droplet) by ``pipelines/sph_surface_tension.py --model
pair_potential``
and stored in ``sph/data/surface_tension_calibration.json`` as K against R/ds; a case asking
for γ gets ε = γ ds^(d−1)/K(R/ds), interpolated in log(R/ds) and held constant outside the
measured range.

The thesis instead fitted ε = S_f P_atm V/(L np) (Eq. 4.6) = S_f P_atm dsᵈ/L with
S_f = 1.5668e-9 m: ε ∝ ds³/L at fixed particle count, which makes its γ depend on the droplet
size L — a sign of the bulk pair virial its σ = ds leaves in (sph.pair_potential).
"""
import json
import math
from pathlib import Path

import numpy as np

from .pair_potential import CUTOFF_RATIO, broken_bond_tension

TABLE = Path(__file__).with_name("data") / "surface_tension_calibration.json"
CSF_TABLE = Path(__file__).with_name("data") / "csf_calibration.json"

#: thesis Eq. 4.6 length factor [m] and the atmospheric pressure it uses [Pa]
THESIS_SF = 1.5668e-9
P_ATM = 101325.0


def load_table(path: Path = TABLE) -> dict:
    if not path.exists():
        return {}
    return json.loads(path.read_text())


def lattice_estimate(dim: int, h_ratio: float = 1.8) -> float:
    """K from the broken-bond energy of the initial lattice (a first guess only)."""
    return broken_bond_tension(2.0 * h_ratio / CUTOFF_RATIO, dim)


def calibration_constant(dim: int, radius_over_spacing: float | None = None,
                         table: dict | None = None) -> tuple[float, str]:
    """K at R/ds (None: the flattest interface measured) and where it came from."""
    table = load_table() if table is None else table
    points = sorted(table.get(str(dim), []), key=lambda p: p["radius_over_spacing"])
    if not points:
        return lattice_estimate(dim), "lattice broken-bond estimate (no calibration stored)"
    x = np.log([p["radius_over_spacing"] for p in points])
    k = np.array([p["K"] for p in points])
    at = x[-1] if radius_over_spacing is None else math.log(radius_over_spacing)
    where = "flat-interface limit" if radius_over_spacing is None else f"R/ds = {radius_over_spacing:.3g}"
    flag = "" if table.get("validated", True) else "; UNVALIDATED: its checks missed the target"
    return float(np.interp(at, x, k)), f"Laplace calibration ({len(points)} droplets, {where}{flag})"


def epsilon_for(surface_tension: float, spacing: float, dim: int,
                radius: float | None = None, table: dict | None = None) -> tuple[float, float, str]:
    """ε [J or J/m] that gives ``surface_tension`` [N/m] at ``spacing`` [m]; returns
    (ε, K, source)."""
    k, source = calibration_constant(dim, None if radius is None else radius / spacing, table)
    return surface_tension * spacing ** (dim - 1) / k, k, source


def surface_tension_for(epsilon: float, spacing: float, dim: int,
                        radius: float | None = None, table: dict | None = None) -> float:
    """The inverse: γ [N/m] that ε gives at ``spacing``."""
    k, _ = calibration_constant(dim, None if radius is None else radius / spacing, table)
    return k * epsilon / spacing ** (dim - 1)


def thesis_epsilon(volume: float, length: float, n_particles: int) -> float:
    """Thesis Eq. 4.6: ε = S_f P_atm V / (L np) [J]."""
    return THESIS_SF * P_ATM * volume / (length * n_particles)


# ---------------------------------------------------------------------- continuum surface force
def fit_csf(radius_over_spacing, k_raw) -> tuple[float, float]:
    """(K, ℓ/ds) from the raw CSF's Laplace ratios k_raw = γ_measured/γ of relaxed droplets.

    The outermost particles of a relaxed drop sit ℓ inside its volume-equivalent radius R, so
    the raw force sees the curvature of radius R − ℓ, and its surface layer carries K times
    the flat lattice's δ-integral: γ_measured/γ = K R/(R − ℓ), i.e. 1/k_raw = (1 − ℓ/R)/K is
    linear in ds/R. Least squares over ≥ 2 drops."""
    x = 1.0 / np.asarray(radius_over_spacing, float)
    y = 1.0 / np.asarray(k_raw, float)
    slope, intercept = np.polyfit(x, y, 1)
    return float(1.0 / intercept), float(-slope / intercept)


def csf_constants(dim: int, h_ratio: float, path: Path = CSF_TABLE) -> tuple[tuple[float, float], str]:
    """((K, ℓ/ds), source) for the CSF at ``h_ratio``: (1, 0) if none is stored for it."""
    table = load_table(path)
    entry = table.get(str(dim), {}).get(f"{h_ratio:g}")
    if entry is None:
        return (1.0, 0.0), f"continuum surface force, uncalibrated at h = {h_ratio:g} ds in {dim}D"
    flag = "" if table.get("validated", True) else "; UNVALIDATED: its checks missed the target"
    return ((entry["K"], entry["inset_over_spacing"]),
            f"continuum surface force, Laplace calibration (K = {entry['K']:.4f}, "
            f"ℓ = {entry['inset_over_spacing']:.3f} ds{flag})")
