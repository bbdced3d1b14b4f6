"""The figures of issue 19 (docs/physics.md: "Uncertainty budget", "Inertia and entrance",
"Capillary drive", "Across pressures"), printed and written to OUT/figures.json.

    python pipelines/physics_figures.py [--only inertial,coverage,budget,capillary,pressures,sph2d]
                                        [--renders 40] [--out results/physics_figures]

* inertial — the issue's inertial case (water, 300 µm × 1 mm, 500 Pa, a 1 cm × 250 µm tube):
  the front of the full lumped ODE from rest at the inlet (frontrheo.inertia), sampled at
  2000 fps over 0.5–4.5 mm with 1 µm noise, analysed through its trace with --density and at
  the default (water's): η with inertia modelled, the quasi-steady fit beside it and the
  first-order estimate of its error on which the analysis decides to model inertia;
* coverage — renders (frontrheo.synthetic) whose stated inputs are off by random amounts
  drawn from their stated standard uncertainties, analysed as recordings (the scale read off
  the walls): how often η = 1 mPa·s lies inside the reported 95 % interval;
* budget — the uncertainty budget of each sample recording (sample_data/*.avi with its
  sidecar), as given (sensitivities only) and with a bench's tolerances;
* capillary — a render of capillary filling (no pressure, no tube; a 50 mPa·s liquid,
  γ = 64 mN/m, θ = 40°) analysed with γ and θ;
* pressures — renders of one fluid at 300/400/500 Pa with p_c = 2γ cos θ (1/b + 1/w) in their
  fronts but not in their setups, fitted together (frontrheo.group_fit): η and p_c;
* sph2d — the inertial case as an sph2d run (sph/cases/channel/water_300um.toml at 500 Pa behind
  1 cm of tube, to 2 mm, with the experiment's inlet: the tube's and the port's inertia and
  kinetic energy, from rest; at 15 and 10 µm, ~2 min on two cores), analysed through its trace (the leading
  edge) and through its column (the volume front) as `frontrheo compare` does, the fluid given
  as Newtonian: η with inertia modelled and quasi-steady, against the case's 1 mPa·s; and each front's rms against
  frontrheo.inertia's balance with the channel's development loss K(∞), with Shah's
  developing-flow K(x⁺) instead, and with none.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from frontrheo.analysis import analyze_trace, analyze_video
from frontrheo.config import Setup, resolve_setup
from frontrheo.group_fit import fit_pressure_series
from frontrheo.inertia import Inertia, integrate
from frontrheo.inertia_check import check_inertia
from frontrheo.kinematics import FrontTrace
from frontrheo.synthetic import Look, filling_trace, synthesize
from frontrheo.theory import Tube
from frontrheo.uncertainty import budget_of, video_of

ROOT = Path(__file__).resolve().parents[1]

LOOK = Look(width_px=480, height_px=160, px_per_m=100e3, dust=10)
WATER = Setup(height=150e-6, width=1e-3, pressure=500.0, tubes=(Tube(0.01, 125e-6),), surface_tension=0.0728,
              contact_angle=math.radians(60.0), inlet_offset=0.5e-3, fps=500.0)
#: the stated standard uncertainties of the coverage renders
TOLERANCES = {"height": 2e-6, "width": 10e-6, "pressure": 5.0, "tube0_length": 0.2e-3, "tube0_radius": 2e-6,
              "surface_tension": 0.5e-3, "contact_angle": math.radians(3.0)}
#: a bench's tolerances for the sample recordings' budget
BENCH = {"height": "±2um", "width": "±10um", "pressure": "±1%", "tube": "±0.2mm:±2um", "temperature": "22C±0.5K"}


def inertial() -> dict:
    setup = Setup(height=300e-6, width=1e-3, pressure=500.0, tubes=(Tube(0.01, 250e-6),))
    t = np.arange(0.0, 0.04, 1 / 2000)
    x, _ = integrate(t, 500.0, 1e-3, 1.0, setup.channel, setup.tubes, Inertia(998.0), 0.0, 0.0, 0.0)
    keep = (x > 0.5e-3) & (x < 4.5e-3)
    rng = np.random.default_rng(0)
    trace = FrontTrace(np.arange(keep.sum()), t[keep], x[keep] + rng.normal(0, 1e-6, keep.sum()),
                       np.full(keep.sum(), 1e-6))
    given = Setup(**{**setup.__dict__, "density": 998.0, "fluid": "newtonian"})
    modelled = analyze_trace(trace, given)
    default = analyze_trace(trace, Setup(**{**setup.__dict__, "fluid": "newtonian"}))  # water's 998.2 kg/m³
    qs = modelled.fits["newtonian_quasi_steady"]
    c = modelled.checks
    out = {"eta_inertia_mPa_s": modelled.fits["newtonian"].params["eta"] * 1e3,
           "eta_quasi_steady_mPa_s": qs.params["eta"] * 1e3, "quasi_steady_r_squared": qs.r_squared,
           "eta_default_density_mPa_s": default.fits["newtonian"].params["eta"] * 1e3,
           "estimated_quasi_steady_bias": check_inertia(given, trace.t, qs.curve, qs.params["eta"], 1.0,
                                                        None).quasi_steady_bias,
           "reynolds_channel": c["reynolds_channel"], "reynolds_tube": c["reynolds_tube"],
           "startup_time_ms": c["startup_time_s"] * 1e3, "window_ms": c["window_s"] * 1e3,
           "share_mean": c["inertia_entrance_share_mean"], "share_max": c["inertia_entrance_share_max"]}
    print(f"inertial case: η = {out['eta_inertia_mPa_s']:.4f} mPa·s with inertia and entrance "
          f"({out['eta_inertia_mPa_s'] - 1:+.2%} of the truth), quasi-steady {out['eta_quasi_steady_mPa_s']:.4f} "
          f"({out['eta_quasi_steady_mPa_s'] - 1:+.1%}, R² = {out['quasi_steady_r_squared']:.5f}); "
          f"Re {c['reynolds_channel']:.0f} (channel), {c['reynolds_tube']:.0f} (tube); start-up "
          f"{out['startup_time_ms']:.2f} ms against {out['window_ms']:.1f} ms; inertia and entrance "
          f"{out['share_mean']:.1%} of the drive on average, {out['share_max']:.0%} at most; "
          f"the first-order estimate of the quasi-steady error {out['estimated_quasi_steady_bias']:+.1%}; at the "
          f"default density (water's) η = {out['eta_default_density_mPa_s']:.4f} mPa·s")
    return out


def _render(folder: Path, name: str, setup: Setup, eta: float, frames: int, t_enter: float, seed: int) -> Path:
    t, x = filling_trace(setup, eta, 1.0, setup.fps, frames, t_enter)
    path = folder / f"{name}.avi"
    synthesize(path, t, x, LOOK.with_(inlet_offset=setup.edge_offset, seed=seed), setup.fps)
    return path


def coverage(renders: int) -> dict:
    rng = np.random.default_rng(19)
    z, covered, stat_only = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(renders):
            path = _render(Path(tmp), f"r{k}", WATER, 1e-3, 90, 0.03, seed=k)
            d = {key: rng.normal(0.0, u) for key, u in TOLERANCES.items()}
            tube = WATER.tubes[0]
            stated = Setup(**{**WATER.__dict__, "height": WATER.height + d["height"],
                              "width": WATER.width + d["width"], "pressure": WATER.pressure + d["pressure"],
                              "tubes": (Tube(tube.length + d["tube0_length"], tube.radius + d["tube0_radius"]),),
                              "surface_tension": WATER.surface_tension + d["surface_tension"],
                              "contact_angle": WATER.contact_angle + d["contact_angle"],
                              "tolerances": TOLERANCES, "fluid": "newtonian"})
            e = budget_of(analyze_video(path, stated)).estimates["eta"]
            z.append((e.value - 1e-3) / e.combined)
            covered.append(abs(e.value - 1e-3) <= e.expanded)
            stat_only.append(abs(e.value - 1e-3) <= 2 * e.statistical)
            path.unlink()
    out = {"renders": renders, "covered": float(np.mean(covered)), "covered_by_stderr_alone": float(np.mean(stat_only)),
           "z_std": float(np.std(z, ddof=1)), "z_mean": float(np.mean(z)), "z_max_abs": float(np.max(np.abs(z)))}
    print(f"coverage: the truth inside η ± 2 u_c in {out['covered']:.0%} of {renders} perturbed renders "
          f"(by the fit's standard error alone: {out['covered_by_stderr_alone']:.0%}); (η − truth)/u_c has "
          f"mean {out['z_mean']:+.2f}, std {out['z_std']:.2f}, largest {out['z_max_abs']:.2f}")
    return out


def budgets() -> dict:
    out = {}
    for video in sorted((ROOT / "sample_data").glob("*.avi")):
        for label, flags in (("as given", {}), ("bench tolerances", _bench(video))):
            a = analyze_video(video, resolve_setup(video, flags))
            b = budget_of(a)
            print(f"{video.name}, {label}:")
            print("\n".join(f"  {line}" for line in b.lines()))
            out[f"{video.stem} ({label})"] = {"headline": b.headline, "value": b.estimates[b.headline].value,
                                              "u_c": b.estimates[b.headline].combined,
                                              "terms": [(t.key, t.sensitivity(b.headline, b.estimates[b.headline].value),
                                                         t.contribution.get(b.headline)) for t in b.terms]}
    return out


def _bench(video: Path) -> dict:
    """The sidecar's values with a bench's tolerances appended."""
    from frontrheo.config import read_sidecar

    side = read_sidecar(video)
    flags = {k: f"{side[k]}{BENCH[k]}" for k in ("height", "width", "pressure") if k in side}
    length, radius = side["tube"][0].split(":")
    tol_l, tol_r = BENCH["tube"].split(":")
    flags.update(tube=[f"{length}{tol_l}:{radius}{tol_r}"], temperature=BENCH["temperature"])
    return flags


def capillary() -> dict:
    setup = Setup(height=150e-6, width=1e-3, surface_tension=0.064, contact_angle=math.radians(40.0),
                  inlet_offset=0.5e-3, fps=500.0)
    with tempfile.TemporaryDirectory() as tmp:
        a = analyze_video(_render(Path(tmp), "capillary", setup, 0.05, 150, 0.01, seed=3), setup)
    eta = a.rheology.fits["newtonian"].params["eta"]
    b = budget_of(a)
    out = {"eta_mPa_s": eta * 1e3, "error": eta / 0.05 - 1, "p_c_Pa": setup.capillary_pressure,
           "u_c_mPa_s": b.estimates["eta"].combined * 1e3,
           "washburn_exponent_m": a.rheology.fits["exponent"].params["m"]}
    print(f"capillary filling (p_c = {out['p_c_Pa']:.0f} Pa alone): η = {out['eta_mPa_s']:.3f} mPa·s against 50 "
          f"({out['error']:+.2%}; u_c = {out['u_c_mPa_s']:.2g} mPa·s from the walls' scale), front exponent "
          f"m = {out['washburn_exponent_m']:.4f}")
    return out


def pressures() -> dict:
    true = Setup(**{**WATER.__dict__, "contact_angle": math.radians(75.0)})
    p_c = true.capillary_pressure
    recordings, scale_u = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k, p in enumerate((300.0, 400.0, 500.0)):
            setup = Setup(**{**true.__dict__, "pressure": p})
            stated = Setup(**{**setup.__dict__, "surface_tension": None, "contact_angle": None, "fluid": "newtonian"})
            a = analyze_video(_render(Path(tmp), f"p{p:.0f}", setup, 1e-3, 110, 0.03, seed=10 + k), stated)
            recordings.append((a.rheology.trace, stated))
            video = video_of(a)
            common = np.sqrt(video.wall_width_u**2 - video.wall_width_u_statistical**2)
            scale_u.append((common / video.wall_width_px, video.wall_width_u_statistical / video.wall_width_px))
    g = fit_pressure_series(recordings, scale_u=float(np.mean([c for c, _ in scale_u])),
                            scale_u_each=[e for _, e in scale_u])
    single = [analyze_trace(tr, s).fits["newtonian"].params["eta"] * 1e3 for tr, s in recordings]
    out = {"p_c_true_Pa": p_c, "p_c_Pa": g.params["p_c"], "p_c_u_Pa": g.uncertainty("p_c"),
           "eta_mPa_s": g.params["eta"] * 1e3, "eta_u_mPa_s": g.uncertainty("eta") * 1e3,
           "eta_single_p_c_0_mPa_s": single, "r_squared": g.r_squared}
    print(f"pressure series 300/400/500 Pa, p_c unknown: η = {out['eta_mPa_s']:.4f} ± {out['eta_u_mPa_s']:.2g} mPa·s "
          f"({out['eta_mPa_s'] - 1:+.2%}), p_c = {out['p_c_Pa']:.1f} ± {out['p_c_u_Pa']:.2g} Pa against "
          f"{p_c:.1f} ({out['p_c_Pa'] / p_c - 1:+.1%}); each alone with p_c = 0: η = "
          + ", ".join(f"{e:.3f}" for e in single) + " mPa·s")
    return out


#: the particle spacings of the sph2d figure: 20 and 30 particles across the height
SPH2D_SPACINGS = ("15um", "10um")


def sph2d(out: Path) -> dict:
    case = (ROOT / "sph" / "cases" / "channel" / "water_300um.toml").read_text()
    for old, new in (('pressure = "300Pa"', 'pressure = "500Pa"'),
                     ('tube = ["2cm:250um"]', 'tube = ["1cm:250um"]\ninlet = "experiment"        # sph.channel.inlet'),
                     ('end_position = "4mm"', 'end_position = "2mm"'), ('length = "5mm"', 'length = "3mm"')):
        case = case.replace(old, new)
    out.mkdir(parents=True, exist_ok=True)
    print("sph2d inertial case (the experiment's inlet, from rest), analysed as frontrheo compare does:")
    return {spacing: _sph2d_run(out, case.replace('spacing = "15um"', f'spacing = "{spacing}"'), spacing)
            for spacing in SPH2D_SPACINGS}


def _sph2d_run(out: Path, case: str, spacing: str) -> dict:
    """Run ``case`` and analyse its leading edge (the trace) and its column (the volume front)."""
    import subprocess

    import h5py

    from frontrheo.compare import analysis_setup
    from frontrheo.runfile import read_run

    path = out / f"sph2d_inertial_{spacing}.toml"
    path.write_text(case)
    run_path = path.with_suffix(".h5")
    run_path.unlink(missing_ok=True)
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sph.cli", "run", str(path), "-o", str(run_path), "--quiet"], check=True,
                   cwd=ROOT)
    wall = time.perf_counter() - started
    run = read_run(run_path)
    with h5py.File(run_path, "r") as f:
        fronts = {"leading edge (the trace)": run.x_m, "column (volume)": f["trace/x_volume_m"][()]}
    setup = analysis_setup(run, fluid="newtonian")  # the channel without side walls, inertia at the fluid's density
    eta, t = run.K_n[0], run.t_s
    result = {"wall_s": wall, "steps": len(t) - 1}
    print(f"  ds = {spacing} ({wall:.0f} s wall, {len(t) - 1} steps to {run.x_m[-1] * 1e3:.1f} mm):")
    for name, x in fronts.items():
        fits = analyze_trace(FrontTrace(np.arange(len(t)), t, x, np.zeros_like(t)), setup).fits
        r = result[name] = {"eta_error_inertia": fits["newtonian"].params["eta"] / eta - 1,
                            "eta_error_quasi_steady": fits["newtonian_quasi_steady"].params["eta"] / eta - 1,
                            "rms_um": {k: float(np.sqrt(np.mean((m - x) ** 2)) * 1e6)
                                       for k, m in _channel_entrances(t, setup).items()}}
        print(f"    {name}: η {r['eta_error_inertia']:+.2%} off with inertia modelled, quasi-steady "
              f"{r['eta_error_quasi_steady']:+.1%}; rms against the balance with the channel's development loss "
              + ", ".join(f"{k} {v:.1f} µm" for k, v in r["rms_um"].items()))
    return result


def _channel_entrances(t, setup: Setup) -> dict:
    """x(t) [m] of frontrheo.inertia's balance for ``setup`` (η = 1 mPa·s) from rest at t = 0,
    with the channel's development loss K(∞)·½ρU² (as frontrheo has it), with Shah's (1978)
    developing-flow K(x⁺) between plates (x⁺ = x/(D_h Re), f Re = 24, K(∞) = 0.674,
    C = 2.9e-5) instead, and with none (the channel's entrance 1·½ρU² alone)."""
    from dataclasses import replace

    from scipy.integrate import solve_ivp

    from frontrheo.inertia import channel_entrance, lumped

    rho, eta, d_h = setup.density, 1e-3, 2 * setup.height
    coef = lumped(1.0, setup.channel, setup.tubes, Inertia(rho))
    k_inf = channel_entrance(0.0) - 1.0

    def shah(x, u):
        xp = max(x, 1e-12) * eta / (rho * max(u, 1e-12) * d_h**2)
        lead = 3.44 / np.sqrt(xp)
        return 4 * xp * (lead + (24.0 + 0.674 / (4 * xp) - lead) / (1 + 2.9e-5 / xp**2) - 24.0)

    def front(development):
        plain = replace(coef, kinetic=coef.kinetic - k_inf)

        def rhs(_t, y):
            kinetic = plain.kinetic + development(y[0], y[1])
            spent = plain.viscous(y[0], y[1], eta, 1.0) + 0.5 * rho * kinetic * y[1] * abs(y[1])
            return [y[1], (setup.drive - spent) / (rho * (plain.mass + y[0]))]

        return solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-9, atol=[1e-13, 1e-10]).y[0]

    return {"K(∞)": front(lambda x, u: k_inf), "Shah's K(x⁺)": front(shah), "none": front(lambda x, u: 0.0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="inertial,coverage,budget,capillary,pressures,sph2d")
    ap.add_argument("--renders", type=int, default=40, help="perturbed renders of the coverage figure (default 40)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "physics_figures")
    args = ap.parse_args()
    figures = {"inertial": inertial, "coverage": lambda: coverage(args.renders), "budget": budgets,
               "capillary": capillary, "pressures": pressures, "sph2d": lambda: sph2d(args.out)}
    results = {}
    for name in args.only.split(","):
        started = time.perf_counter()
        results[name] = figures[name]()
        print(f"  ({name}: {time.perf_counter() - started:.0f} s)")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "figures.json").write_text(json.dumps(results, indent=2, default=float) + "\n")


if __name__ == "__main__":
    main()
