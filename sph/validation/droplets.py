"""Droplets for the surface-tension pipeline (pipelines/sph_surface_tension.py) and its
tests: a droplet case, the relaxed Laplace pressure of a square (cube) drop, and the mode-2
oscillation of a circle (sphere) with its damped-cosine fit (thesis §4.2–4.3)."""
import math
import time
from pathlib import Path

import numpy as np

#: water's surface tension [N/m] and density [kg/m³], and the drops' spacing [m]
GAMMA = 0.0728
RHO = 998.0
DS = 2e-5

#: how long the "relaxed" oscillation start relaxes its lattice-cut ball, in sqrt(ρR³/γ)
RELAX_CAPILLARY_TIMES = 5.0
#: the jitter of a packing k > 0 [ds] (droplet_case)
JITTER = 0.1


def droplet_case(dim, size, spacing=DS, shape="box", viscosity=1e-2, amplitude=0.0, end_time=1e-3,
                 model="csf", start=None, packing=0, solver=None, **fluid):
    """A droplet case; ``start`` = (run.h5, V) starts from that run's last snapshot with the
    mode-2 velocity V [m/s] instead of the shape perturbation ``amplitude``; ``packing`` k > 0
    jitters the lattice by JITTER ds with seed k; ``solver``: more [solver] keys."""
    drop = {"shape": shape, "size": size, "mode2_amplitude": amplitude}
    if packing:
        drop.update(jitter=JITTER, seed=packing)
    if start is not None:
        drop.update(mode2_amplitude=0.0, start_from=str(start[0]), mode2_velocity=start[1])
    return {"scene": "droplet", "dimension": dim, "spacing": spacing, "end_time": end_time,
            "fluid": {"density": RHO, "viscosity": viscosity, **fluid},
            "output": {"snapshot_interval": end_time},
            "solver": {"surface_force": model, **(solver or {})},
            "droplet": drop}


def run(data, every=10, csf_calibration=None):
    from sph.case import parse_case
    from sph.simulation import Simulation

    sim = Simulation(parse_case(data), csf_calibration)
    sim.solver.initialise()
    rows, t0 = [], time.perf_counter()
    while sim.solver.t < sim.case.end_time:
        sim.solver.step()
        if sim.solver.steps % every == 0:
            rows.append(sim.sample())
    series = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return sim, series, time.perf_counter() - t0


def capillary_time(dim, size):
    """sqrt(ρ R³/γ) of the drop of a square/cube of edge ``size`` [s]."""
    r = size * (1 / math.sqrt(math.pi) if dim == 2 else (3 / (4 * math.pi)) ** (1 / 3))
    return math.sqrt(RHO * r**3 / GAMMA)


def relaxed_laplace(dim, n, spacing, fluid, model, viscosity, relax, csf_calibration=None, packing=0,
                    solver=None):
    """Relax an n-particle-wide square/cube (``packing``, ``solver``: see droplet_case); γ from
    the last 40 % of the run."""
    size = n * spacing
    data = droplet_case(dim, size, spacing, viscosity=viscosity, model=model,
                        end_time=relax * capillary_time(dim, size), packing=packing, solver=solver, **fluid)
    sim, s, wall = run(data, csf_calibration=csf_calibration)
    last = int(0.6 * len(s["time_s"]))
    tail = s["surface_tension_N_per_m"][last:]
    ke = s["kinetic_energy_J"]
    # the same Laplace estimate from the mechanical (virial) interior pressure
    mechanical = s["interior_pressure_Pa"][last:].mean() / s["interior_sph_pressure_Pa"][last:].mean()
    return sim, {"dim": dim, "n": n, "packing": packing, "spacing_m": spacing, "radius_m": sim.scene.radius,
                 "radius_over_spacing": sim.scene.radius / spacing,
                 "gamma_N_per_m": float(tail.mean()), "gamma_std": float(tail.std()),
                 "gamma_virial_N_per_m": float(tail.mean() * mechanical),
                 "c0_m_per_s": sim.parameters["sound_speed_m_per_s"],
                 "density_error_mean": float(s["density_error_mean"][-1]),
                 "kinetic_energy_end_over_peak": float(ke[-1] / ke.max()),
                 "n_particles": sim.solver.n_fluid, "steps": sim.solver.steps, "wall_s": wall,
                 "series": {k: s[k] for k in ("time_s", "kinetic_energy_J", "surface_tension_N_per_m")}}


def damped_cosine_fit(t, d):
    from scipy.optimize import curve_fit

    def model(t, off, a, tau, omega, phi):
        return off + a * np.exp(-t / tau) * np.cos(omega * t + phi)

    off = d[-len(d) // 4:].mean()
    crossings = t[1:][np.diff(np.sign(d - off)) != 0]
    omega0 = math.pi / np.mean(np.diff(crossings)) if len(crossings) > 2 else 2 * math.pi / (t[-1] / 3)
    # the first swing's amplitude and phase: a cosine (shape start) or a sine (velocity start)
    a0 = float(np.max(np.abs(d - off)))
    phase0 = math.acos(float(np.clip((d[0] - off) / a0, -1.0, 1.0))) * (-1.0 if d[1] > d[0] else 1.0)
    p0 = (off, a0, t[-1], omega0, phase0)
    popt, _ = curve_fit(model, t, d, p0=p0, maxfev=20000)
    return dict(zip(("offset", "amplitude", "tau", "omega", "phase"), popt)), model(t, *popt)


def relaxed_ball(dim, size, spacing, fluid, model, csf_calibration, path, packing=0):
    """Relax a lattice-cut ball of diameter ``size`` (``packing``: see droplet_case) at
    μ = 0.05 Pa·s and write the run to ``path``; its wall time [s]."""
    from sph.case import parse_case
    from sph.output import RunWriter
    from sph.simulation import Simulation

    end = RELAX_CAPILLARY_TIMES * math.sqrt(RHO * (size / 2) ** 3 / GAMMA)
    sim = Simulation(parse_case(droplet_case(dim, size, spacing, "ball", 0.05, 0.0, end, model,
                                             packing=packing, **fluid)), csf_calibration)
    t0 = time.perf_counter()
    with RunWriter(path, sim.parameters, sim.case.text, sim.scene.particles()) as w:
        sim.run(w)
    return time.perf_counter() - t0


def oscillation(dim, across, spacing, fluid, model, periods=4.0, viscosity=1e-3, amplitude=0.1,
                csf_calibration=None, start="shape", out=None, packing=0):
    """Mode-2 oscillation of a circle/sphere ``across`` spacings wide, from a shape perturbation
    of amplitude a (``start="shape"``) or from a relaxed ball given the mode-2 flow V = a R ω
    (``"relaxed"``, the relaxed run written to ``out``); ``packing``: see droplet_case."""
    size = across * spacing
    omega2 = (6 if dim == 2 else 8) * GAMMA / (RHO * (size / 2) ** 3)
    end = periods * 2 * math.pi / math.sqrt(omega2)
    relax_wall = 0.0
    if start == "relaxed":
        path = Path(out) / f"relaxed_{dim}d.h5"
        relax_wall = relaxed_ball(dim, size, spacing, fluid, model, csf_calibration, path, packing)
        data = droplet_case(dim, size, spacing, "ball", viscosity, 0.0, end, model,
                            start=(path, amplitude * 0.5 * size * math.sqrt(omega2)), **fluid)
    else:
        data = droplet_case(dim, size, spacing, "ball", viscosity, amplitude, end, model,
                            packing=packing, **fluid)
    sim, s, wall = run(data, every=5, csf_calibration=csf_calibration)
    t, d = s["time_s"], s["deformation"]
    fit, curve = damped_cosine_fit(t, d)
    radius = sim.scene.radius
    gamma_laplace = float(s["surface_tension_N_per_m"][len(t) // 2:].mean())

    def period(gamma):
        return 2 * math.pi / math.sqrt((6 if dim == 2 else 8) * gamma / (RHO * radius**3))

    return {"dim": dim, "start": start, "relax_wall_s": relax_wall,
            "radius_m": radius, "radius_over_spacing": radius / spacing,
            "n_particles": sim.solver.n_fluid, "period_s": 2 * math.pi / abs(fit["omega"]),
            "period_theory_s": period(GAMMA), "period_theory_laplace_s": period(gamma_laplace),
            "gamma_laplace_N_per_m": gamma_laplace, "decay_time_s": fit["tau"],
            "decay_time_theory_s": radius**2 / ((4 if dim == 2 else 5) * viscosity / RHO),
            "offset": fit["offset"], "steps": sim.solver.steps, "wall_s": wall,
            "source": sim.parameters["calibration_source"],
            "series": {"time_s": t, "deformation": d, "fit": curve}}
