"""Start-up plane Poiseuille flow (Morris et al. 1997) at three resolutions: relative L2 error of
the velocity profile against the series solution at several times, and its convergence.

    python pipelines/sph_poiseuille.py [--quick] [--h-ratio 1.8] [--gradient-correction]
                                       [--out results/sph_poiseuille]

d = 1 mm, ν = 1e-6 m²/s, F = 1e-4 m/s² (u_max = 1.25e-5 m/s), walls of wall particles
(Adami BC), periodic along x. The benchmark resolution is d/ds = 40.
"""
import argparse
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--h-ratio", type=float, default=1.8, help="h/ds (thesis: 1.8)")
    ap.add_argument("--gradient-correction", action="store_true",
                    help="the pressure gradient scaled by its lattice normalisation ([solver] gradient_correction)")
    ap.add_argument("--out", default=str(ROOT / "results" / "sph_poiseuille"))
    args = ap.parse_args(argv)
    import taichi as ti

    from sph.validation.poiseuille import run_startup

    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN)
    plan = [(2, 10, 0.5), (2, 20, 0.5)] if args.quick else \
        [(2, 10, 1.0), (2, 20, 1.0), (2, 40, 1.0), (3, 10, 1.0), (3, 20, 1.0)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results, all_profiles = [], {}
    for dim, per_gap, end in plan:
        r, prof = run_startup(dim, per_gap, end, args.h_ratio, args.gradient_correction)
        results.append(r)
        all_profiles[(dim, per_gap)] = prof
        errs = "  ".join(f"t={t:g}s: {100*e:.2f}%" for t, e in r["errors"].items())
        print(f"{dim}D h/ds={args.h_ratio:g} d/ds={per_gap:3d} (N={r['n_fluid']}, {r['steps']} steps, {r['wall_s']:.0f} s): {errs}",
              flush=True)
    for dim in sorted({r["dim"] for r in results}):
        rs = [r for r in results if r["dim"] == dim]
        t_last = max(rs[0]["errors"])
        for a, b in zip(rs[:-1], rs[1:]):
            order = np.log(a["errors"][t_last] / b["errors"][t_last]) / np.log(b["per_gap"] / a["per_gap"])
            print(f"{dim}D convergence at t={t_last:g} s, d/ds {a['per_gap']}→{b['per_gap']}: order {order:.2f}")
    _figure(all_profiles, out)
    (out / "report.json").write_text(json.dumps(results, indent=1))
    print("wrote", out / "report.json")


def _figure(profiles, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sph.scenes.poiseuille import poiseuille_velocity

    fig, ax = plt.subplots(figsize=(6, 4))
    y = np.linspace(0, 1e-3, 200)
    key = max(k for k in profiles if k[0] == 2)
    for t, (yp, u) in profiles[key].items():
        ax.plot(yp * 1e3, u * 1e6, ".", ms=2)
        ax.plot(y * 1e3, poiseuille_velocity(y, t, 1e-3, 1e-4, 1e-6) * 1e6, "k-", lw=0.7)
    ax.set(xlabel="y [mm]", ylabel="u [µm/s]", title=f"start-up Poiseuille, 2D, d/ds = {key[1]}")
    fig.tight_layout()
    fig.savefig(out / "poiseuille.png", dpi=110)


if __name__ == "__main__":
    main()
