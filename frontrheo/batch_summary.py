"""What ``frontrheo batch`` prints: a line per recording and per group, and a line per
pressure series."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from .decimals import fixed


def format_batch(table: pd.DataFrame, groups: dict[str, dict], out: Path) -> str:
    """The terminal summary: one line per recording, one per group."""
    lines = [f"frontrheo batch — {len(table)} recordings, "
             + ", ".join(f"{(table['status'] == s).sum()} {s}" for s in ("ok", "current", "failed"))]
    for _, r in table.iterrows():
        est = _estimate_text(r.get("eta_mPa_s"), r.get("K_Pa_sn"), r.get("n"), r.get("fluid"))
        lines.append(f"  {r['recording']:<24} {r['group']:<18} {r['status']:<8} {est}{r['reason']}")
    for name, g in groups.items():
        s = g["stats"]
        if s["fluid"] == "newtonian" and s["eta_mPa_s"] is not None:
            est = f"η = {fixed(s['eta_mPa_s'])} ± {_fmt(s['eta_std_mPa_s'])} mPa·s"
        else:
            est = f"K = {_fmt(s['K_Pa_sn'])} ± {_fmt(s['K_std_Pa_sn'])} Pa·sⁿ, n = {_fmt(s['n'])} ± {_fmt(s['n_std'])}"
        n = s["n_replicates"]
        lines.append(f"  group {name}: {n} replicate{'s' if n != 1 else ''} ({s['fluid']}), {est}")
    lines.append(f"  written: {out}/ (batch.csv, groups.csv, groups.json, group_fronts.csv, "
                 "group_segments.csv, group_fits.json, batch_report.png, recordings/)")
    return "\n".join(lines)


def _estimate_text(eta, K, n, fluid) -> str:
    if fluid == "newtonian" and pd.notna(eta):
        return f"η = {fixed(eta)} mPa·s  "
    if fluid == "power-law" and pd.notna(K):
        return f"K = {K:.4g} Pa·sⁿ, n = {n:.3f}  "
    return ""


def _fmt(v) -> str:
    return "–" if v is None or v != v else f"{v:.4g}"


def format_pressure_series(series: dict[str, dict]) -> str:
    """One line per pressure series, for the terminal."""
    if not series:
        return ("  no group spans several pressures: put recordings of one fluid and channel at several pressures "
                "in one manifest group to fit them together (shared η and p_c)")
    lines = []
    for group, s in series.items():
        if "error" in s:
            lines.append(f"  pressure series {group}: not fitted ({s['error']})")
            continue
        f = s["fit"]
        if f["failed"]:
            lines.append(f"  pressure series {group}: the fit failed ({f['failed']})")
            continue
        est = (f"η = {fixed(f['eta_Pa_s'] * 1e3)} ± {f['eta_u_Pa_s'] * 1e3:.2g} mPa·s" if f["fluid"] == "newtonian" else
               f"K = {f['K_Pa_sn']:.4g} ± {f['K_u_Pa_sn']:.2g} Pa·sⁿ, n = {f['n']:.4f} ± {f['n_u']:.2g}; "
               f"τ = {f['tau_ref_Pa']:.4g} ± {f['tau_ref_u_Pa']:.2g} Pa at γ̇_ref = {f['gamma_ref_1_s']:.4g} 1/s")
        lines.append(f"  pressure series {group} ({', '.join(f'{p:g}' for p in f['pressures_Pa'])} Pa): {est}, "
                     f"p_c = {f['p_c_Pa']:.4g} ± {f['p_c_u_Pa']:.2g} Pa (shared, fitted; R² = {f['r_squared']:.6f})")
    return "\n".join(lines)
