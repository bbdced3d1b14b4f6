"""Surface tension: Laplace calibration, checks and mode-2 oscillation (thesis §4.2–4.3), with
the droplets of sph.validation.droplets.

Continuum surface force (default, sph.surface_force):

1. Calibrate: relax square (cube) droplets under the raw force, (K, ℓ/ds) = (1, 0), at
   μ = 0.05 Pa·s for 20 capillary times, and take γ_raw = R ΔP (2D) or R ΔP/2 (3D) from the
   interior EOS pressure (mean of the last 40 % of the run). Each drop is relaxed in
   PACKINGS[d] packings: the lattice cut with every particle jittered by up to JITTER ds
   (seeds 1, 2, …; [droplet] jitter, seed). The lattice cut itself is mirror-symmetric, and
   stays so to round-off while it relaxes: it freezes into a symmetric packing whose Laplace
   pressure is not that of a generic drop (2D, R/ds = 13.5: ×1.140 against 1.195, 1.218, 1.217,
   1.217, 1.217 for five jittered cuts; R/ds = 27.1: ×1.124 against 1.137–1.138), as the
   channel's centre-line row is not a generic front (sph.channel.case). In 3D the jittered
   drops of the calibration's size (R/ds = 8.7) do not settle (kinetic energy 1e-2 of its peak
   at the end, γ swinging by ±6 % in time), so 3D stays with the lattice cut (PACKINGS[3] = 0),
   whose checks hold. Fit K and ℓ of
   γ_raw/γ = K R/(R − ℓ) over the drops' packing means (sph.calibration.fit_csf). Written to
   sph/data/csf_calibration.json (not with --quick).
2. Check: one physical droplet at two particle spacings per dimension, with the fitted
   constants, in as many packings: the packing mean of γ against the target 72.8 mN/m
   (tolerance 3 %), with its standard error and the scatter of single packings.
3. Oscillate: a circle (sphere) of water, μ = 5 mPa·s, in mode 2, started two ways: a
   "shape" start cut from the lattice with R(θ) = R0 (1 + a cos 2θ) (2D) or R0 (1 + a P2) (3D)
   (at 1 mPa·s its staircase surface throws particles off the tips), and a "relaxed" start: a
   ball cut from the lattice relaxed at μ = 0.05 Pa·s for RELAX_CAPILLARY_TIMES capillary
   times (written to OUT/relaxed_<d>d.h5), then given the mode-2 potential flow of the same
   amplitude, V = a R ω (sph.scenes.droplet, start_from and mode2_velocity). The period from a
   damped-cosine fit of the deformation D(t) against T = 2π/ω, ω² = 6γ/(ρR³) (2D) or
   8γ/(ρR³) (3D), and the decay time against R²/(4ν) (2D) or R²/(5ν) (3D) (Lamb). Both starts
   cut the lattice as the calibration does: jittered (seed 1) in 2D, as is in 3D.

``--raw-scan N,N,…`` only measures the raw ratio γ_raw/γ of relaxed square drops N particles
wide (the calibration's input, from the EOS and from the virial interior pressure), in
``--packings`` jittered packings (default 0: the lattice cut alone), to see its scatter with
the packing; nothing is stored. ``--packings P`` also replaces PACKINGS for the calibration and
checks.

Pair potential (--model pair_potential, the thesis' model, sph.pair_potential): relax square
droplets from ε0 = γ ds^(d−1)/K_lattice and measure K = γ ds^(d−1)/ε at each R/ds, check drops
between them through the table (sph/data/surface_tension_calibration.json), oscillate, and
compare with the thesis' ε = S_f P_atm V/(L np) (Eq. 4.6).

    python pipelines/sph_surface_tension.py [--quick] [--model csf|pair_potential]
                                            [--oscillation-only] [--starts shape,relaxed]
                                            [--raw-scan 24,28,32,36,40,48] [--packings P]
                                            [--dims 2,3]
                                            [--out results/sph_surface_tension]
"""
import argparse
import json
import math
from pathlib import Path

import numpy as np

from sph.validation.droplets import DS, GAMMA, JITTER, oscillation, relaxed_laplace

ROOT = Path(__file__).resolve().parents[1]

TOLERANCE = 0.03

#: CSF droplets, (particles across, spacing [m]); the checks are one drop at two spacings
CSF_PLAN = {2: {"calibrate": [(24, DS), (48, DS)], "check": [(32, DS), (50, 1.28e-5)]},
            3: {"calibrate": [(14, DS), (20, DS)], "check": [(16, DS), (20, 1.6e-5)]}}
CSF_QUICK = {2: {"calibrate": [(24, DS), (36, DS)], "check": [(30, DS)]}}
#: packings each calibration and check drop is relaxed in (jittered lattice cuts, seeds 1, 2, …,
#: by droplets.JITTER)
PACKINGS = {2: 4, 3: 0}
PACKINGS_QUICK = 2
#: mode-2 oscillation, (diameter in spacings, spacing)
OSCILLATION = {2: (36, DS), 3: (32, DS)}


def print_oscillation(res):
    print(f"oscillate {res['dim']}D ({res['start']} start) R/ds={res['radius_over_spacing']:5.2f}: "
          f"T={res['period_s']*1e3:.4f} ms, "
          f"theory {res['period_theory_s']*1e3:.4f} ms (γ target, "
          f"{100*(res['period_s']/res['period_theory_s']-1):+.1f} %), "
          f"{res['period_theory_laplace_s']*1e3:.4f} ms (γ Laplace {res['gamma_laplace_N_per_m']*1e3:.1f} mN/m); "
          f"decay {res['decay_time_s']*1e3:.3f} ms vs {res['decay_time_theory_s']*1e3:.3f} ms "
          f"({100*(res['decay_time_s']/res['decay_time_theory_s']-1):+.0f} %); offset D∞={res['offset']:.4f}; "
          f"{res['n_particles']} particles, {res['wall_s']:.0f} s (+{res['relax_wall_s']:.0f} s relaxing)",
          flush=True)


def oscillations(dim, csf_calibration, args, report):
    """The mode-2 oscillation of OSCILLATION[dim] from each of ``args.starts``."""
    across, spacing = OSCILLATION[dim]
    for start in args.starts:
        osc = oscillation(dim, across, spacing, {"surface_tension": GAMMA}, "csf", viscosity=5e-3,
                          csf_calibration=csf_calibration, start=start, out=args.out_dir,
                          packing=min(PACKINGS[dim], 1))
        report["oscillation"].append(osc)
        print_oscillation(osc)


def csf_laplace(dim, n, spacing, packings, calibration, what, report):
    """Relax the n-wide drop in ``packings`` jittered packings (seeds 1 … packings; 0: the lattice
    cut alone) under the CSF with ``calibration`` (K, ℓ/ds); each run goes to report[what].
    Returns the packing statistics of γ/γ_target."""
    ratios = []
    for packing in range(1, packings + 1) if packings else [0]:
        _, res = relaxed_laplace(dim, n, spacing, {"surface_tension": GAMMA}, "csf", 0.05, 20.0,
                                 calibration, packing)
        report[what].append(res)
        ratios.append(res["gamma_N_per_m"] / GAMMA)
        print(f"{what:9s} {dim}D n={n:3d} ds={spacing*1e6:.1f} µm R/ds={res['radius_over_spacing']:5.2f} "
              f"packing {packing}: γ/γ_target = {ratios[-1]:.4f} ± {res['gamma_std'] / GAMMA:.4f} (EOS), "
              f"{res['gamma_virial_N_per_m'] / GAMMA:.4f} (virial), KE end/peak "
              f"{res['kinetic_energy_end_over_peak']:.1e}, {res['n_particles']} particles, "
              f"{res['steps']} steps, {res['wall_s']:.0f} s", flush=True)
    ratios = np.array(ratios)
    std = float(ratios.std(ddof=1)) if len(ratios) > 1 else 0.0
    stats = {"radius_over_spacing": report[what][-1]["radius_over_spacing"], "spacing_m": spacing,
             "packings": packings, "ratio_mean": float(ratios.mean()), "ratio_std": std,
             "ratio_sem": std / math.sqrt(len(ratios)), "ratios": ratios.tolist()}
    if len(ratios) > 1:
        print(f"{what:9s} {dim}D n={n:3d} mean of {packings} packings: ×{stats['ratio_mean']:.4f} ± "
              f"{stats['ratio_sem']:.4f} (standard error; one packing scatters by {std:.4f})", flush=True)
    return stats


def raw_scan(args, report):
    """The raw force's Laplace ratio γ_raw/γ of relaxed square/cube drops args.raw_scan
    particles wide (ds = 20 µm), from the EOS and the virial interior pressure; nothing stored."""
    for dim in args.dims:
        for n in args.raw_scan:
            csf_laplace(dim, n, DS, args.packings or 0, (1.0, 0.0), "calibration", report)


def csf(args, report):
    from sph import calibration

    if args.raw_scan:
        return raw_scan(args, report)
    if args.oscillation_only:
        for dim in args.dims:
            constants, source = calibration.csf_constants(dim, 1.8)
            print(f"{dim}D: {source}", flush=True)
            oscillations(dim, constants, args, report)
        return
    plan = {d: v for d, v in (CSF_QUICK if args.quick else CSF_PLAN).items() if d in args.dims}
    table = calibration.load_table(calibration.CSF_TABLE)  # keeps the dimensions not rerun
    table.update({"description": "continuum surface force (sph.surface_force): γ_raw/γ = K R/(R − ℓ) "
                            "from the Laplace pressure of relaxed square/cube droplets, the mean over "
                            "packings (pipelines/sph_surface_tension.py), h = 1.8 ds"})
    for dim, sizes in plan.items():
        packings = args.packings if args.packings is not None else \
            (PACKINGS_QUICK if args.quick else PACKINGS[dim])
        raw = [csf_laplace(dim, n, spacing, packings, (1.0, 0.0), "calibration", report)
               for n, spacing in sizes["calibrate"]]
        k, inset = calibration.fit_csf([r["radius_over_spacing"] for r in raw], [r["ratio_mean"] for r in raw])
        print(f"{dim}D: K = {k:.4f}, ℓ = {inset:.3f} ds", flush=True)
        checks = []
        for n, spacing in sizes["check"]:
            c = csf_laplace(dim, n, spacing, packings, (k, inset), "check", report)
            checks.append(c)
            print(f"check     {dim}D n={n:3d} ds={spacing*1e6:.1f} µm R/ds={c['radius_over_spacing']:5.2f}: "
                  f"γ = {c['ratio_mean'] * GAMMA * 1e3:.2f} ± {c['ratio_sem'] * GAMMA * 1e3:.2f} mN/m "
                  f"(target 72.8, {100 * (c['ratio_mean'] - 1):+.2f} %; single packings "
                  f"{100 * (min(c['ratios']) - 1):+.1f} … {100 * (max(c['ratios']) - 1):+.1f} %)", flush=True)
        if not args.quick:
            oscillations(dim, (k, inset), args, report)
        table[str(dim)] = {"1.8": {
            "K": k, "inset_over_spacing": inset, "packings": packings, "jitter_over_spacing": JITTER if packings else 0.0,
            "drops": [{"radius_over_spacing": r["radius_over_spacing"], "gamma_raw_over_gamma": r["ratio_mean"],
                       "packing_std": r["ratio_std"], "packings": r["ratios"]} for r in raw],
            "checks": [{"radius_over_spacing": c["radius_over_spacing"], "spacing_m": c["spacing_m"],
                        "gamma_measured_N_per_m": c["ratio_mean"] * GAMMA,
                        "standard_error_N_per_m": c["ratio_sem"] * GAMMA,
                        "packings_N_per_m": [r * GAMMA for r in c["ratios"]],
                        "gamma_target_N_per_m": GAMMA} for c in checks]}}
    table["validated"] = all(abs(c["gamma_measured_N_per_m"] / GAMMA - 1) <= TOLERANCE
                             for d in ("2", "3") if d in table for c in table[d]["1.8"]["checks"])
    if not args.quick:
        calibration.CSF_TABLE.write_text(json.dumps(table, indent=1, ensure_ascii=False) + "\n")
        print("wrote", calibration.CSF_TABLE, "(validated)" if table["validated"] else "(NOT validated)")


def pair_potential(args, report):
    from sph import calibration

    plan = {2: ([12, 20], [16]), 3: ([6, 8], [7])} if args.quick else \
        {2: ([12, 20, 32], [16, 26]), 3: ([8, 12, 16], [10, 14])}
    dims = [2] if args.quick else [2, 3]
    table = {}

    def laplace(dim, n, epsilon):
        sim, res = relaxed_laplace(dim, n, DS, {"epsilon": epsilon}, "pair_potential", 1e-2, 6.0)
        res.update(epsilon=epsilon, K=res["gamma_N_per_m"] * DS ** (dim - 1) / epsilon,
                   thesis_epsilon=calibration.thesis_epsilon((n * DS) ** dim, n * DS, sim.solver.n_fluid))
        return res

    for dim in dims:
        k_lattice = calibration.lattice_estimate(dim)
        for n in plan[dim][0]:
            res = laplace(dim, n, GAMMA * DS ** (dim - 1) / k_lattice)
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
            print(f"{dim}D: K = {np.round(ks, 3).tolist()} is not consistent across R/ds; not stored", flush=True)
    for dim in [d for d in dims if str(d) in table]:
        for n in plan[dim][1]:
            radius = n * DS * (1 / math.sqrt(math.pi) if dim == 2 else (3 / (4 * math.pi)) ** (1 / 3))
            eps, _, _ = calibration.epsilon_for(GAMMA, DS, dim, radius, table)
            res = laplace(dim, n, eps)
            res["error"] = res["gamma_N_per_m"] / GAMMA - 1
            report["check"].append(res)
            print(f"check     {dim}D n={n:3d} R/ds={res['radius_over_spacing']:5.2f} "
                  f"γ={res['gamma_N_per_m']*1e3:7.2f}±{res['gamma_std']*1e3:.2f} mN/m "
                  f"(target 72.8, {100*res['error']:+.1f} %)", flush=True)
    validated = bool(report["check"]) and all(abs(r["error"]) <= TOLERANCE for r in report["check"])
    if not args.quick:
        calibration.TABLE.write_text(json.dumps({
            "description": "K = γ ds^(d−1)/ε from the Laplace pressure of relaxed square/cube "
                           "droplets (pipelines/sph_surface_tension.py --model pair_potential), "
                           "h = 1.8 ds, c0 rule of sph.simulation",
            **table, "validated": validated,
            "checks": [{"dim": r["dim"], "radius_over_spacing": r["radius_over_spacing"],
                        "gamma_target_N_per_m": GAMMA, "gamma_measured_N_per_m": r["gamma_N_per_m"]}
                       for r in report["check"]]}, indent=1, ensure_ascii=False))
        print("wrote", calibration.TABLE, "(validated)" if validated else "(NOT validated: checks beyond 3 %)")
    for dim, across in ([(2, 24)] if args.quick else [(2, 30), (3, 16)]):
        eps, _, _ = calibration.epsilon_for(GAMMA, DS, dim, across * DS / 2, table)
        res = oscillation(dim, across, DS, {"epsilon": eps}, "pair_potential")
        report["oscillation"].append(res)
        print_oscillation(res)
    for res in report["calibration"]:
        if res["dim"] == 3:
            g_thesis = res["K"] * res["thesis_epsilon"] / DS**2
            print(f"thesis Eq. 4.6 at n={res['n']}: ε = {res['thesis_epsilon']:.3e} J gives "
                  f"γ = {g_thesis*1e3:.2f} mN/m here; calibrated ε = {GAMMA*DS**2/res['K']:.3e} J")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2D only, small droplets, nothing stored")
    ap.add_argument("--model", choices=("csf", "pair_potential"), default="csf")
    ap.add_argument("--dims", type=lambda v: [int(d) for d in v.split(",")], default=[2, 3],
                    help="dimensions to calibrate (csf), e.g. 2 or 2,3")
    ap.add_argument("--oscillation-only", action="store_true",
                    help="csf: only the mode-2 oscillations, with the stored calibration")
    ap.add_argument("--raw-scan", type=lambda v: [int(n) for n in v.split(",")], default=[],
                    help="csf: only the raw Laplace ratio of square drops this many particles wide, "
                         "e.g. 24,28,32,36,40,48 (nothing stored)")
    ap.add_argument("--packings", type=int, default=None,
                    help="csf: jittered packings per drop (default: PACKINGS; 0 for --raw-scan: "
                         "the lattice cut alone)")
    ap.add_argument("--starts", type=lambda v: v.split(","), default=["shape", "relaxed"],
                    help="csf oscillation starts, shape and/or relaxed (default both)")
    ap.add_argument("--out", default=str(ROOT / "results" / "sph_surface_tension"))
    args = ap.parse_args(argv)
    if set(args.starts) - {"shape", "relaxed"}:
        ap.error("--starts takes shape and/or relaxed")
    if (args.oscillation_only or args.raw_scan) and (args.quick or args.model != "csf"):
        ap.error("--oscillation-only and --raw-scan go with the csf model and without --quick")
    import taichi as ti

    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN)
    out = Path(args.out) / args.model
    out.mkdir(parents=True, exist_ok=True)
    args.out_dir = out
    report = {"model": args.model, "calibration": [], "check": [], "oscillation": []}
    (csf if args.model == "csf" else pair_potential)(args, report)
    _figures(report, out)
    serial = json.loads(json.dumps(report, default=lambda a: np.asarray(a).tolist()))
    (out / "report.json").write_text(json.dumps(serial, indent=1))
    print("wrote", out / "report.json", "and", out / "surface_tension.png")


def _figures(report, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for r in report["calibration"] + report["check"]:
        if r.get("packing", 0) > 1:
            continue  # the first packing's relaxation stands for the others
        s = r["series"]
        label = f"{r['dim']}D n={r['n']} ds={r['spacing_m']*1e6:.0f} µm"
        ax[0].semilogy(s["time_s"], s["kinetic_energy_J"], label=label)
        ax[1].plot(s["time_s"], np.asarray(s["surface_tension_N_per_m"]) * 1e3, label=label)
    ax[0].set(xlabel="t [s]", ylabel="kinetic energy [J or J/m]", title=f"relaxation ({report['model']})")
    ax[1].set(xlabel="t [s]", ylabel="γ = R ΔP (/2) [mN/m]", ylim=(-50, 250), title="Laplace estimate")
    ax[1].axhline(GAMMA * 1e3, color="k", lw=0.5)
    for r in report["oscillation"]:
        s = r["series"]
        ax[2].plot(s["time_s"], s["deformation"], label=f"{r['dim']}D SPH, {r.get('start', 'shape')} start")
        ax[2].plot(s["time_s"], s["fit"], "--", label=f"{r['dim']}D fit")
    ax[2].set(xlabel="t [s]", ylabel="deformation D", title="mode-2 oscillation")
    for a in ax:
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "surface_tension.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
