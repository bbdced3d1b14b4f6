"""The short summary an analysis prints on the terminal."""
from __future__ import annotations

from pathlib import Path

from .analysis import EXPONENT_TUBE_SHARE
from .analysis_result import Analysis
from .decimals import fixed

COLUMNS = [("x_mid_mm", "x_mid mm", "{:8.2f}"), ("v_mm_s", "v mm/s", "{:9.3f}"),
           ("tau_w_Pa", "τ_w Pa", "{:8.3f}"), ("gamma_a_1_s", "γ̇_a 1/s", "{:9.1f}"),
           ("n_prime", "n′", "{:6.3f}"), ("gamma_w_1_s", "γ̇_w 1/s", "{:9.1f}"),
           ("eta_mPa_s", "η mPa·s", "{:8.4f}")]


def format_summary(analysis: Analysis, out: Path | None = None) -> str:
    """The terminal summary: the segments, the fits, the uncertainty budget and the notes."""
    from .uncertainty import budget_of

    rh = analysis.rheology
    lines = [f"frontrheo — {analysis.source}",
             f"  frames {analysis.track.frames_read} read, {len(rh.trace)} tracked; "
             f"{analysis.fps:g} fps ({analysis.fps_source}); {analysis.px_per_m * 1e-3:.2f} px/mm "
             f"({analysis.scale_source}); {analysis.frames_per_s:.0f} frames/s analysed",
             f"  flow {analysis.direction}; fluid: {rh.fluid or 'undetermined'} ({rh.fluid_reason})"]
    cols = [c for c in COLUMNS if c[0] in rh.segments]
    if len(rh.segments):
        lines.append("  " + " ".join(f"{h:>9}" for _, h, _ in cols))
        for _, row in rh.segments.iterrows():
            lines.append("  " + " ".join(f"{fmt.format(row[k]):>9}" for k, _, fmt in cols))
    f = {k: v for k, v in rh.fits.items() if not v.failed}  # failed fits are named in the notes
    if rh.fluid == "newtonian" and "newtonian" in f:
        nf = f["newtonian"]
        lines.append(f"  η = {fixed(nf.params['eta'] * 1e3)} ± {nf.stderr['eta'] * 1e3:.2g} (stat) mPa·s "
                     f"({_how(nf)}; R² = {nf.r_squared:.6f}, MSE = {nf.mse * 1e6:.3g} mm²)")
    if "newtonian_quasi_steady" in f and rh.fluid == "newtonian":
        lines.append(f"  quasi-steady fit beside it: η = {fixed(f['newtonian_quasi_steady'].params['eta'] * 1e3)} mPa·s")
    if "power_law" in f:
        pf = f["power_law"]
        lines.append(f"  power law: K = {pf.params['K']:.4g} ± {pf.stderr['K']:.2g} Pa·sⁿ, "
                     f"n = {pf.params['n']:.4f} ± {pf.stderr['n']:.2g} ({_how(pf)}, tube included; "
                     f"R² = {pf.r_squared:.6f}); at γ̇_ref = {pf.params['gamma_ref']:.4g} 1/s (the measured range's "
                     f"middle): τ = {pf.params['tau_ref']:.4g} ± {pf.stderr['tau_ref']:.2g} Pa, "
                     f"η = {pf.params['tau_ref'] / pf.params['gamma_ref'] * 1e3:.4g} mPa·s")
    if "power_law_quasi_steady" in f and rh.fluid == "power-law":
        q = f["power_law_quasi_steady"]
        lines.append(f"  quasi-steady fit beside it: K = {q.params['K']:.4g} Pa·sⁿ, n = {q.params['n']:.4f}")
    if "flow_curve" in f:
        fc = f["flow_curve"]
        lines.append(f"  flow curve: K = {fc.params['K']:.4g} Pa·sⁿ, n = {fc.params['n']:.4f} ± {fc.stderr['n']:.2g}")
    if "exponent" in f:
        ef = f["exponent"]
        share = ef.params["tube_share"]
        n_text = (f"→ n = m/(1−m) = {ef.params['n']:.3f}" if share <= EXPONENT_TUBE_SHARE
                  else "(n = m/(1−m) does not apply: the tube dominates)")
        lines.append(f"  front exponent x ∝ t^m: m = {ef.params['m']:.4f} {n_text} (tube share of resistance {share:.0%})")
    budget = budget_of(analysis)
    if budget is not None:
        lines.append("  uncertainty budget (tolerances are k = 1 standard uncertainties):")
        lines.extend(f"    {row}" for row in budget.lines())
    lines.extend(f"  note: {n}" for n in rh.notes)
    if out is not None:
        lines.append(f"  written: {out}/ (front.csv, segments.csv, summary.json, report.png)")
    return "\n".join(lines)


def _how(fit) -> str:
    """How a front fit was made, for the terminal: the ODE with inertia, or the closed form."""
    return "front ODE fit with inertia and entrance" if "inertia" in fit.name else "closed-form x(t) fit"
