"""The start-up plane Poiseuille flow of ``pipelines/sph_poiseuille.py`` and
``pipelines/sph_smoothing_length.py``: the shipped ``poiseuille{2,3}d.toml`` case at a resolution,
its velocity profile's relative L2 error against the series solution at :data:`TIMES`."""
import time
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from pathlib import Path

import numpy as np

CASES = Path(__file__).resolve().parents[1] / "cases"
#: the times [s] the profile is compared at
TIMES = (0.05, 0.1, 0.2, 0.5, 1.0)


def run_startup(dim, per_gap, end, h_ratio=1.8, gradient_correction=False) -> tuple[dict, dict]:
    """The flow d/ds = ``per_gap`` to ``end`` [s]: its errors at each of :data:`TIMES` up to
    ``end``, and the profiles (y, u) there."""
    from sph.case import parse_case
    from sph.particles import ParticleType
    from sph.scenes.poiseuille import poiseuille_velocity
    from sph.simulation import Simulation

    data = tomllib.loads((CASES / f"poiseuille{dim}d.toml").read_text())
    data.update(spacing=1e-3 / per_gap, end_time=end,
                solver={"h_ratio": h_ratio, "gradient_correction": gradient_correction})
    sim = Simulation(parse_case(data))
    s, p, nu = sim.solver, sim.case.scene_params, sim.case.fluid.kinematic_viscosity
    s.initialise()
    errors, profiles, t0 = {}, {}, time.perf_counter()
    for t in [t for t in TIMES if t <= end + 1e-12]:
        while s.t < t - 1e-12:
            s.advance(t - 1e-12)
        a = s.f.to_numpy("x", "v", "kind")
        fluid = a["kind"] == ParticleType.FLUID
        y, u = a["x"][fluid, 1], a["v"][fluid, 0]
        exact = poiseuille_velocity(y, s.t, p.gap, p.body_force, nu)
        errors[t] = float(np.sqrt(np.sum((u - exact) ** 2) / np.sum(exact**2)))
        profiles[t] = (y, u)
    return {"dim": dim, "per_gap": per_gap, "h_ratio": h_ratio, "gradient_correction": gradient_correction,
            "n_fluid": s.n_fluid, "steps": s.steps, "wall_s": time.perf_counter() - t0, "errors": errors}, profiles
