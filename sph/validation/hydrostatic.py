"""The hydrostatic column of ``pipelines/sph_hydrostatic.py`` and ``pipelines/sph_smoothing_length.py``:
the shipped ``hydrostatic{2,3}d.toml`` case at a resolution, run to rest, and its pressure profile's
error against ρ g (H − z)."""
import time
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from pathlib import Path

import numpy as np

CASES = Path(__file__).resolve().parents[1] / "cases"


def pressure_profile_error(x, p, height, rho_g, spacing, h) -> tuple:
    """max |⟨p⟩_bin − ρ g (H − z)| / (ρ g H) over bins of 2 ds below the kernel-truncated top
    (H − 2h); with the bins' mean heights and pressures."""
    z = x[:, -1]
    edges = np.arange(0.0, height - 2 * h, 2 * spacing)
    zc, pc = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (z >= lo) & (z < hi)
        if m.any():
            zc.append(z[m].mean())
            pc.append(p[m].mean())
    zc, pc = np.array(zc), np.array(pc)
    return float(np.abs(pc - rho_g * (height - zc)).max() / (rho_g * height)), zc, pc


def run_column(dim, per_height, end, h_ratio=1.8, gradient_correction=False) -> dict:
    """The column H/ds = ``per_height`` to ``end`` [s]: its pressure error (of ρ g H), density
    errors, kinetic-energy decay and profile. A leak through a wall raises SolverError."""
    from sph.case import parse_case
    from sph.particles import ParticleType
    from sph.simulation import Simulation

    data = tomllib.loads((CASES / f"hydrostatic{dim}d.toml").read_text())
    data.update(spacing=1e-3 / per_height, end_time=end,
                solver={"h_ratio": h_ratio, "gradient_correction": gradient_correction})
    sim = Simulation(parse_case(data))
    s, p = sim.solver, sim.case.scene_params
    s.initialise()
    rows, t0 = [], time.perf_counter()
    while s.t < end:
        s.step()
        if s.steps % 10 == 0:
            rows.append(sim.sample())
    a = s.f.to_numpy("x", "p", "kind")
    fluid = a["kind"] == ParticleType.FLUID
    err, zc, pc = pressure_profile_error(a["x"][fluid], a["p"][fluid], p.height,
                                         sim.case.fluid.density * p.gravity, sim.case.spacing, s.config.h)
    ke = np.array([r["kinetic_energy_J"] for r in rows])
    return {"dim": dim, "per_height": per_height, "h_ratio": h_ratio, "gradient_correction": gradient_correction,
            "n_fluid": s.n_fluid, "steps": s.steps, "wall_s": time.perf_counter() - t0, "pressure_error": err,
            "density_error_mean": rows[-1]["density_error_mean"],
            "density_error_max": rows[-1]["density_error_max"],
            "ke_final_over_peak": float(ke[-1] / ke.max()), "profile": (zc.tolist(), pc.tolist())}
