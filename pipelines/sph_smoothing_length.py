"""Accuracy against cost over the smoothing length h/ds: which h the shipped cases should run at.

    python pipelines/sph_smoothing_length.py [--h-ratios 1.2,1.3,1.4,1.5,1.6,1.8,2.0] [--rounds 2]
                                             [--costs-only] [--out results/sph_smoothing_length]
                                             [--figure PATH]

For each h/ds, with and without ``[solver] gradient_correction`` (the pressure gradient scaled by
its lattice normalisation C, sph.viscosity.gradient_correction), the three validation targets:

- hydrostatic column, 2D, H/ds = 20, to 0.05 s: the largest pressure error, of ρ g H (≤ 2 %);
- start-up Poiseuille flow, 2D, d/ds = 40, at t = 1 s: the relative L2 error (≤ 1 %);
- Laplace: the continuum surface force calibrated at that h (K, ℓ fitted to relaxed square drops
  24 and 48 particles wide, the lattice cut, as pipelines/sph_surface_tension.py does at 1.8 ds
  with four packings) and checked on a drop 32 wide: γ against 72.8 mN/m (≤ 3 %).

and the cost: the production step at that h with the CSF (sph.validation.step_timing, a resting
drop of ~10 K particles, 2D and 3D, best of five 50-step means, the fastest of ``--rounds``
rounds over every h in turn), ns per particle per step, and,
because the acoustic step Δt = C h/c0 shrinks with h, per simulated time relative to 1.8 ds. A
run that fails (a particle thrown off, a blow-up) is recorded as failed with its reason. The
costs are timed first, before the accuracy runs, on one otherwise idle machine. Slow: about
35 min on two cores (32 min of accuracy runs, 2026-12-17).
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
H_RATIOS = "1.2,1.3,1.4,1.5,1.6,1.8,2.0"
TARGETS = {"hydrostatic": 2.0, "poiseuille": 1.0, "laplace": 3.0}  # % (issue 22's targets)
CALIBRATE, CHECK = (24, 48), 32  # drop widths [particles]


def costs(ratios: list[float], rounds: int) -> dict:
    """The step's cost at each h/ds, 2D and 3D: the fastest of ``rounds`` rounds, each timing
    every h in turn (so that a slow spell of a shared machine falls on all of them)."""
    from sph.validation.step_timing import time_sph

    out = {f"{h:g}": {} for h in ratios}
    for _ in range(rounds):
        for h in ratios:
            for dim, side in ((2, 100), (3, 22)):
                r = time_sph(dim, side, 50, 5, h, "csf")
                best = out[f"{h:g}"].get(f"{dim}d")
                if best is None or r["ns_per_particle_step"] < best["ns"]:
                    out[f"{h:g}"][f"{dim}d"] = {"ns": r["ns_per_particle_step"],
                                                "cpu_ns": r["cpu_ns_per_particle_step_per_core"],
                                                "n": r["n"], "neighbours": r["neighbours_within_support"]}
    return out


def _failed(exc) -> dict:
    return {"failed": str(exc).splitlines()[0]}


def laplace(h_ratio: float, correction: bool) -> dict:
    """The CSF calibrated at ``h_ratio`` and checked, in % of γ (or the failure)."""
    from sph import calibration
    from sph.errors import SolverError
    from sph.validation.droplets import DS, GAMMA, relaxed_laplace

    solver = {"h_ratio": h_ratio, "gradient_correction": correction}

    def relax(n, constants):
        _, r = relaxed_laplace(2, n, DS, {"surface_tension": GAMMA}, "csf", 0.05, 20.0, constants, 0, solver)
        return r["radius_over_spacing"], r["gamma_N_per_m"] / GAMMA

    try:
        raw = [relax(n, (1.0, 0.0)) for n in CALIBRATE]
        k, inset = calibration.fit_csf([r for r, _ in raw], [g for _, g in raw])
        radius, ratio = relax(CHECK, (k, inset))
    except SolverError as exc:
        return _failed(exc)
    return {"K": k, "inset_over_spacing": inset, "raw": raw, "check_radius_over_spacing": radius,
            "error_percent": 100.0 * (ratio - 1.0)}


def accuracy(h_ratio: float, correction: bool) -> dict:
    from sph.errors import SolverError
    from sph.validation.hydrostatic import run_column
    from sph.validation.poiseuille import run_startup

    out = {}
    try:
        out["hydrostatic"] = {"error_percent": 100.0 * run_column(2, 20, 0.05, h_ratio, correction)["pressure_error"]}
    except SolverError as exc:
        out["hydrostatic"] = _failed(exc)
    try:
        out["poiseuille"] = {"error_percent": 100.0 * run_startup(2, 40, 1.0, h_ratio, correction)[0]["errors"][1.0]}
    except SolverError as exc:
        out["poiseuille"] = _failed(exc)
    out["laplace"] = laplace(h_ratio, correction)
    return out


def _cell(entry: dict) -> str:
    return "failed" if "failed" in entry else f"{entry['error_percent']:+.2f}"


def table(report: dict) -> str:
    base = report["1.8"]["cost"]
    lines = ["| h/ds | correction | hydrostatic % | Poiseuille % | Laplace % | 2D ns (neighbours) | 3D ns (neighbours) "
             "| per simulated time, 2D / 3D (× 1.8 ds) |", "|---|---|---|---|---|---|---|---|"]
    for key, r in report.items():
        h, c = float(key), r["cost"]
        rel = [c[d]["ns"] / h / (base[d]["ns"] / 1.8) for d in ("2d", "3d")]
        for corr in ("off", "on"):
            a = r[corr]
            lines.append(f"| {key} | {corr} | {_cell(a['hydrostatic'])} | {_cell(a['poiseuille'])} | "
                         f"{_cell(a['laplace'])} | {c['2d']['ns']:.0f} ({c['2d']['neighbours']:.1f}) | "
                         f"{c['3d']['ns']:.0f} ({c['3d']['neighbours']:.0f}) | {rel[0]:.2f} / {rel[1]:.2f} |")
    return "\n".join(lines)


def figure(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = np.array([float(k) for k in report])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    for name, colour in (("hydrostatic", "C0"), ("poiseuille", "C1"), ("laplace", "C2")):
        for corr, style in (("off", "--"), ("on", "-")):
            err = np.array([abs(r[corr][name].get("error_percent", np.nan)) for r in report.values()])
            ax.plot(h, err, style, color=colour, marker="o", label=f"{name}, correction {corr}")
            failed = [float(k) for k, r in report.items() if "failed" in r[corr][name]]
            ax.plot(failed, [TARGETS[name]] * len(failed), "x", color=colour, ms=9)
        ax.axhline(TARGETS[name], color=colour, lw=0.6, ls=":")
    ax.set(xlabel="h / ds", ylabel="|error| [%]", yscale="log",
           title="accuracy (dotted: targets; ×: the run failed)")
    ax.legend(fontsize=7)
    for dim, marker, colour, target in (("2d", "o", "C0", 150), ("3d", "s", "C3", 500)):
        ns = np.array([r["cost"][dim]["ns"] for r in report.values()])
        bx.plot(h, ns, marker=marker, color=colour, label=f"{dim.upper()} step [ns/particle/step]")
        bx.plot(h, ns * 1.8 / h, marker=marker, color=colour, ls="--",
                label=f"{dim.upper()} per simulated time (× 1.8/h)")
        bx.axhline(target, color=colour, lw=0.6, ls=":")
    bx.set(xlabel="h / ds", ylabel="ns per particle", yscale="log", title="cost, CSF, ~10 K particles (dotted: targets)")
    bx.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h-ratios", default=H_RATIOS, help="comma-separated h/ds values (1.8 among them)")
    ap.add_argument("--rounds", type=int, default=2, help="rounds of the cost timings (the fastest kept)")
    ap.add_argument("--costs-only", action="store_true", help="time the step only")
    ap.add_argument("--out", default=str(ROOT / "results" / "sph_smoothing_length"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "sph_smoothing_length.png"))
    args = ap.parse_args(argv)
    ratios = [float(v) for v in args.h_ratios.split(",")]
    if 1.8 not in ratios:
        ap.error("--h-ratios must include 1.8, the shipped default the costs are compared with")
    from sph.runtime import init_taichi

    init_taichi("cpu", "f64")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    report = {key: {"cost": c} for key, c in costs(ratios, args.rounds).items()}
    for key, r in report.items():
        print(f"h = {key} ds: 2D {r['cost']['2d']['ns']:.0f} ns, 3D {r['cost']['3d']['ns']:.0f} ns a particle-step",
              flush=True)
    if args.costs_only:
        (out / "costs.json").write_text(json.dumps(report, indent=1))
        print("wrote", out / "costs.json")
        return
    for key, r in report.items():
        for corr in ("off", "on"):
            r[corr] = accuracy(float(key), corr == "on")
            print(f"h = {key} ds, correction {corr}: " + ", ".join(
                f"{name} {_cell(r[corr][name])}" for name in TARGETS) + f"  ({time.perf_counter() - t0:.0f} s)",
                flush=True)
            for name in TARGETS:
                if "failed" in r[corr][name]:
                    print(f"  {name}: {r[corr][name]['failed']}", flush=True)
            (out / "report.json").write_text(json.dumps(report, indent=1))  # as far as it got
    print(table(report))
    figure(report, Path(args.figure))
    print("wrote", out / "report.json", "and", args.figure)


if __name__ == "__main__":
    main()
