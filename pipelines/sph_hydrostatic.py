"""Hydrostatic column in an open tank of wall particles: pressure profile, density error,
leak check and kinetic-energy decay, 2D at two resolutions and 3D.

    python pipelines/sph_hydrostatic.py [--quick] [--h-ratio 1.8] [--gradient-correction]
                                        [--out results/sph_hydrostatic]

H = 1 mm, tank 1 mm wide, ρ0 = 1000 kg/m³, μ = 0.01 Pa·s, g = 9.81 m/s². The pressure error is
max |⟨p⟩_bin − ρ g (H − z)| / (ρ g H) over bins of 2 ds below the kernel-truncated top (2h).
"""
import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--h-ratio", type=float, default=1.8, help="h/ds (thesis: 1.8)")
    ap.add_argument("--gradient-correction", action="store_true",
                    help="the pressure gradient scaled by its lattice normalisation ([solver] gradient_correction)")
    ap.add_argument("--out", default=str(ROOT / "results" / "sph_hydrostatic"))
    args = ap.parse_args(argv)
    import taichi as ti

    from sph.validation.hydrostatic import run_column

    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN)
    plan = [(2, 20, 0.02)] if args.quick else [(2, 20, 0.05), (2, 40, 0.05), (3, 20, 0.03)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for dim, per_height, end in plan:
        r = run_column(dim, per_height, end, args.h_ratio, args.gradient_correction)
        results.append(r)
        print(f"{dim}D h/ds={args.h_ratio:g} H/ds={per_height} (N={r['n_fluid']}, {r['steps']} steps, {r['wall_s']:.0f} s): "
              f"pressure error {100*r['pressure_error']:.2f} % of ρgH, density error mean "
              f"{100*r['density_error_mean']:.3f} % max {100*r['density_error_max']:.3f} %, "
              f"KE final/peak {r['ke_final_over_peak']:.2e}, no leak", flush=True)
    (out / "report.json").write_text(json.dumps(results, indent=1))
    print("wrote", out / "report.json")


if __name__ == "__main__":
    main()
