"""Surface tension of the pair potential: Laplace calibration, check, oscillation (thesis §4.2–4.3).

1. Calibrate: relax square (cube) droplets of n×n (n³) particles from ε0 = γ ds^(d−1)/K_lattice
   and measure γ = R ΔP (2D) or R ΔP/2 (3D) from the mechanical interior pressure (mean of the
   last 40 % of the run). γ ∝ ε under the solver's c0 rule (ρ0 c0² = 100 |P_coh| ∝ ε), so one
   run gives K = γ ds^(d−1)/ε at that R/ds. The table goes to
   sph/data/surface_tension_calibration.json (not with --quick).
2. Check: droplets at R/ds between the calibrated ones, asking for γ through the table.
3. Oscillate: a mode-2 perturbed circle/sphere; the period from a damped-cosine fit of the
   deformation D(t) against T = 2π/ω, ω² = 6γ/(ρR³) (2D) or 8γ/(ρR³) (3D), and the decay
   time against R²/(4ν) (2D) or R²/(5ν) (3D) (Lamb).
4. Compare with the thesis' ε = S_f P_atm V/(L np) (Eq. 4.6).

    python pipelines/sph_surface_tension.py [--quick] [--out results/sph_surface_tension]
"""
import argparse
import json
import math
import sys
import time
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

GAMMA = 0.0728  # water, N/m
DS = 2e-5


def droplet_case(dim, size, shape="box", viscosity=1e-2, amplitude=0.0, end_time=1e-3, **fluid):
    base = tomllib.loads((ROOT / "sph" / "cases" / f"droplet{dim}d.toml").read_text())
    base.update(spacing=DS, end_time=end_time)
    base["fluid"] = {"density": 998.0, "viscosity": viscosity, **fluid}
    base["droplet"] = {"shape": shape, "size": size, "mode2_amplitude": amplitude}
    return base


def run(data, every=10):
    from sph.case import parse_case
    from sph.simulation import Simulation

    sim = Simulation(parse_case(data))
    sim.solver.initialise()
    rows, t0 = [], time.perf_counter()
    while sim.solver.t < sim.case.end_time:
        sim.solver.step()
        if sim.solver.steps % every == 0:
            rows.append(sim.sample())
    series = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return sim, series, time.perf_counter() - t0


def capillary_time(dim, n):
    r = n * DS * (1 / math.sqrt(math.pi) if dim == 2 else (3 / (4 * math.pi)) ** (1 / 3))
    return math.sqrt(998.0 * r**3 / GAMMA)


def laplace(dim, n, epsilon=None, relax=6.0):
    """Relax an n-particle-wide square/cube; γ from the last 40 % of the run."""
    from sph import calibration

    size = n * DS
    fluid = {"epsilon": epsilon} if epsilon else {"surface_tension": GAMMA}
    sim, s, wall = run(droplet_case(dim, size, end_time=relax * capillary_time(dim, n), **fluid))
    tail = s["surface_tension_N_per_m"][int(0.6 * len(s["time_s"])):]
    eps = sim.parameters["epsilon"]
    gamma = float(tail.mean())
    return {"dim": dim, "n": n, "radius_m": sim.scene.radius,
            "radius_over_spacing": sim.scene.radius / DS, "epsilon": eps,
            "gamma_N_per_m": gamma, "gamma_std": float(tail.std()),
            "K": gamma * DS ** (dim - 1) / eps, "c0_m_per_s": sim.parameters["sound_speed_m_per_s"],
            "density_error_mean": float(s["density_error_mean"][-1]),
            "n_particles": sim.solver.n_fluid, "steps": sim.solver.steps, "wall_s": wall,
            "thesis_epsilon": calibration.thesis_epsilon(size**dim, size, sim.solver.n_fluid),
            "series": {k: s[k] for k in ("time_s", "kinetic_energy_J", "surface_tension_N_per_m")}}


def damped_cosine_fit(t, d):
    from scipy.optimize import curve_fit

    def model(t, off, a, tau, omega, phi):
        return off + a * np.exp(-t / tau) * np.cos(omega * t + phi)

    crossings = t[1:][np.diff(np.sign(d - d[-len(d) // 4:].mean())) != 0]
    omega0 = math.pi / np.mean(np.diff(crossings)) if len(crossings) > 2 else 2 * math.pi / (t[-1] / 3)
    p0 = (d[-len(d) // 4:].mean(), d[0] - d[-1], t[-1], omega0, 0.0)
    popt, _ = curve_fit(model, t, d, p0=p0, maxfev=20000)
    return dict(zip(("offset", "amplitude", "tau", "omega", "phase"), popt)), model(t, *popt)


def oscillation(dim, size, epsilon, periods=4.0, viscosity=1e-3, amplitude=0.1):
    """Mode-2 oscillation with ε for the target γ (from the calibration table)."""
    r = size / 2
    omega2 = (6 if dim == 2 else 8) * GAMMA / (998.0 * r**3)
    period = 2 * math.pi / math.sqrt(omega2)
    data = droplet_case(dim, size, "ball", viscosity, amplitude, periods * period, epsilon=epsilon)
    sim, s, wall = run(data, every=5)
    t, d = s["time_s"], s["deformation"]
    fit, model = damped_cosine_fit(t, d)
    radius = sim.scene.radius
    nu = viscosity / 998.0
    gamma_laplace = float(s["surface_tension_N_per_m"][len(t) // 2:].mean())
    theory = 2 * math.pi / math.sqrt((6 if dim == 2 else 8) * GAMMA / (998.0 * radius**3))
    theory_laplace = 2 * math.pi / math.sqrt((6 if dim == 2 else 8) * gamma_laplace / (998.0 * radius**3))
    tau_theory = radius**2 / ((4 if dim == 2 else 5) * nu)
    return {"dim": dim, "radius_m": radius, "radius_over_spacing": radius / DS,
            "n_particles": sim.solver.n_fluid, "period_s": 2 * math.pi / abs(fit["omega"]),
            "period_theory_s": theory, "period_theory_laplace_s": theory_laplace,
            "gamma_laplace_N_per_m": gamma_laplace, "decay_time_s": fit["tau"],
            "decay_time_theory_s": tau_theory, "offset": fit["offset"], "steps": sim.solver.steps,
            "wall_s": wall, "series": {"time_s": t, "deformation": d, "fit": model}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2D only, small droplets")
    ap.add_argument("--out", default=str(ROOT / "results" / "sph_surface_tension"))
    args = ap.parse_args(argv)
    import taichi as ti

    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN)
    from sph import calibration

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plan = {2: ([12, 20], [16]), 3: ([6, 8], [7])} if args.quick else \
        {2: ([12, 20, 32], [16, 26]), 3: ([8, 12, 16], [10, 14])}
    dims = [2] if args.quick else [2, 3]
    table, report = {}, {"calibration": [], "check": [], "oscillation": []}
    for dim in dims:
        k_lattice = calibration.lattice_estimate(dim)
        for n in plan[dim][0]:
            eps0 = GAMMA * DS ** (dim - 1) / k_lattice
            res = laplace(dim, n, epsilon=eps0)
            report["calibration"].append(res)
            print(f"calibrate {dim}D n={n:3d} R/ds={res['radius_over_spacing']:5.2f} "
                  f"γ(ε0)={res['gamma_N_per_m']*1e3:7.2f}±{res['gamma_std']*1e3:.2f} mN/m  "
                  f"K={res['K']:.4f} (lattice {k_lattice:.3f})  {res['wall_s']:.0f} s", flush=True)
        points = [{"radius_over_spacing": r["radius_over_spacing"], "K": r["K"]}
                  for r in report["calibration"] if r["dim"] == dim]
        ks = np.array([p["K"] for p in points])
        if np.all(ks > 0) and ks.max() / ks.min() < 1.25:
            table[str(dim)] = points
        else:  # not a calibration: the Laplace estimate is not a function of R/ds
            print(f"{dim}D: K = {np.round(ks, 3).tolist()} is not consistent across R/ds; "
                  "not stored (cases then fall back to the lattice estimate, flagged)", flush=True)
    for dim in [d for d in dims if str(d) in table]:
        for n in plan[dim][1]:
            radius = n * DS * (1 / math.sqrt(math.pi) if dim == 2 else (3 / (4 * math.pi)) ** (1 / 3))
            eps, k, _ = calibration.epsilon_for(GAMMA, DS, dim, radius, table)
            res = laplace(dim, n, epsilon=eps)
            res["error"] = res["gamma_N_per_m"] / GAMMA - 1
            report["check"].append(res)
            print(f"check     {dim}D n={n:3d} R/ds={res['radius_over_spacing']:5.2f} "
                  f"γ={res['gamma_N_per_m']*1e3:7.2f}±{res['gamma_std']*1e3:.2f} mN/m "
                  f"(target 72.8, {100*res['error']:+.1f} %)", flush=True)
    checks = [{"dim": r["dim"], "radius_over_spacing": r["radius_over_spacing"],
               "gamma_target_N_per_m": GAMMA, "gamma_measured_N_per_m": r["gamma_N_per_m"]}
              for r in report["check"]]
    validated = bool(checks) and all(abs(r["error"]) <= 0.03 for r in report["check"])
    if not args.quick:
        path = calibration.TABLE
        path.parent.mkdir(exist_ok=True)
        path.write_text(json.dumps({
            "description": "K = γ ds^(d−1)/ε from the Laplace pressure of relaxed square/cube "
                           "droplets (pipelines/sph_surface_tension.py), h = 1.8 ds, c0 rule of "
                           "sph.simulation",
            **table, "validated": validated, "checks": checks}, indent=1, ensure_ascii=False))
        print("wrote", path, "(validated)" if validated else "(NOT validated: checks beyond 3 %)")
    for dim, size in ([(2, 24 * DS)] if args.quick else [(2, 30 * DS), (3, 16 * DS)]):
        eps, _, source = calibration.epsilon_for(GAMMA, DS, dim, size / 2, table)
        res = oscillation(dim, size, epsilon=eps)
        res["epsilon_source"] = source
        report["oscillation"].append(res)
        print(f"oscillate {dim}D R/ds={res['radius_over_spacing']:5.2f}: T={res['period_s']*1e3:.4f} ms, "
              f"theory {res['period_theory_s']*1e3:.4f} ms (γ target, "
              f"{100*(res['period_s']/res['period_theory_s']-1):+.1f} %), "
              f"{res['period_theory_laplace_s']*1e3:.4f} ms (γ Laplace {res['gamma_laplace_N_per_m']*1e3:.1f} mN/m); "
              f"decay {res['decay_time_s']*1e3:.3f} ms vs {res['decay_time_theory_s']*1e3:.3f} ms; "
              f"offset D∞={res['offset']:.4f}", flush=True)
    for res in report["calibration"]:
        if res["dim"] == 3:
            k = res["K"]
            g_thesis = k * res["thesis_epsilon"] / DS**2
            print(f"thesis Eq. 4.6 at n={res['n']}: ε = {res['thesis_epsilon']:.3e} J gives "
                  f"γ = {g_thesis*1e3:.2f} mN/m here; calibrated ε = {GAMMA*DS**2/k:.3e} J")
    _figures(report, out)
    serial = json.loads(json.dumps(report, default=lambda a: np.asarray(a).tolist()))
    (out / "report.json").write_text(json.dumps(serial, indent=1))
    print("wrote", out / "report.json")


def _figures(report, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for r in report["calibration"] + report["check"]:
        s = r["series"]
        label = f"{r['dim']}D n={r['n']}"
        ax[0].semilogy(s["time_s"], s["kinetic_energy_J"], label=label)
        ax[1].plot(s["time_s"], np.asarray(s["surface_tension_N_per_m"]) * 1e3, label=label)
    ax[0].set(xlabel="t [s]", ylabel="kinetic energy [J or J/m]")
    ax[1].set(xlabel="t [s]", ylabel="γ = R ΔP (/2) [mN/m]", ylim=(-50, 250))
    ax[1].axhline(72.8, color="k", lw=0.5)
    for r in report["oscillation"]:
        s = r["series"]
        ax[2].plot(s["time_s"], s["deformation"], label=f"{r['dim']}D SPH")
        ax[2].plot(s["time_s"], s["fit"], "--", label=f"{r['dim']}D fit")
    ax[2].set(xlabel="t [s]", ylabel="deformation D")
    for a in ax:
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "surface_tension.png", dpi=110)


if __name__ == "__main__":
    main()
