"""``frontrheo compare --sim run.h5 [--exp RESULTS ...]``: simulation, experiment and theory.

The setup (geometry, pressure, tube, fluid) is read from run.h5 (:mod:`frontrheo.runfile`).
Three x(t) curves are compared, as in thesis Tables 5.1, 5.2, 6.2 and 6.3:

* the simulated trace (run.h5 ``/trace``, t = 0 when the front leaves the inlet);
* the theory for the run's setup and fluid, :func:`frontrheo.theory.front_position` from
  the run's (x0_m, t0_s), by default x = 0 at t = 0 (the closed form, docs/physics.md "Front
  dynamics", "Power-law fluid");
* the experiment: one or more front.csv tables (``analyze`` or ``batch`` results). A
  recording's clock starts anywhere, so each is shifted in time to pass the reference
  position x_ref (:mod:`frontrheo.groups`) when the theory does; several replicates give
  mean ± std on a common grid. Each experiment's rheology is analysed at the setup it was
  recorded at (its summary.json, :mod:`frontrheo.compare_experiments`; the run's where it has
  none), with a note where that differs from the run's.

"A vs B" reports MSE = mean (x_A − x_B)² [mm²] and R² = 1 − Σ(x_A − x_B)²/Σ(x_A − mean x_A)²
(A is the data, B the model), at A's times where both exist. The simulated and the
experimental traces then go through the same :func:`frontrheo.analysis.analyze_trace`
(segments, τ_w, γ̇, η, fits). When run.h5 names or holds a rendered video, the full image
pipeline (:func:`frontrheo.analysis.analyze_video`) runs on it and its error against the
particle trace is reported: RMS and bias [px] and the estimates it would have given.
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .analysis import Rheology, analyze_trace, analyze_video, trace_summary
from .compare_experiments import read_experiments, setup_notes
from .config import Setup
from .fitting import fit_quality
from .groups import estimate_stats, mean_front
from .jsonable import records
from .kinematics import FrontTrace
from .runfile import RunFile, read_run, read_video_frames
from .theory import front_position, front_time

@dataclass
class Comparison:
    """Everything ``compare`` reports; tables carry their units in the column names."""

    run: RunFile
    setup: Setup
    sim: Rheology
    sim_front: pd.DataFrame  # t_s, x_sim_mm, x_theory_mm
    exp: dict[str, Rheology]
    exp_front: pd.DataFrame | None  # t_s, x_mm, x_std_mm, n_replicates, x_theory_mm
    x_ref_mm: float | None
    pairs: pd.DataFrame  # pair, mse_mm2, r_squared, n_points
    estimates: pd.DataFrame  # source, fluid, eta_mPa_s, K_Pa_sn, n, ...
    tracker: dict | None
    notes: list[str] = field(default_factory=list)

    def theory(self, t) -> np.ndarray:
        """Theory front position [m] at times ``t`` [s] for the run's setup and fluid."""
        return theory_front(self.run, self.setup, t)


def compare(sim: str | Path, exp: list[str | Path] = (), group: str | None = None,
            segment: float | None = None) -> Comparison:
    """Compare the run at ``sim`` with theory and with the experiments at ``exp``; ``segment``
    [m] replaces the default segment length of the segmented velocity (a short run needs
    shorter segments for a flow curve)."""
    run = read_run(sim)
    extra = {} if segment is None else {"segment": float(segment)}
    setup = analysis_setup(run, **extra)
    notes: list[str] = []
    if run.generator == "sph-2d":
        notes.append("sph-2d is a vertical slice (f = 1): theory and analysis use the channel without side walls "
                     "(analysis_setup)")
    sim_rh = analyze_trace(run.trace(), setup)
    if sim_rh.fluid != run.fluid["model"]:
        notes.append(f"the sim trace reads as {sim_rh.fluid} ({sim_rh.fluid_reason}) though the run's fluid is "
                     f"{run.fluid['model']}: the fluid is chosen from the trace as for a recording, and an exact "
                     "trace shows any departure from the analysis' front model (docs/usage/compare.md)")
    t = np.asarray(run.t_s, float)
    theory = theory_front(run, setup, t)
    sim_front = pd.DataFrame({"t_s": t, "x_sim_mm": run.x_m * 1e3, "x_theory_mm": theory * 1e3})
    pairs = [_pair("sim vs theory", sim_front["x_sim_mm"], sim_front["x_theory_mm"])]
    estimates = [_estimate("theory (run.h5 fluid)", run), {"source": "sim trace", **trace_summary(sim_rh)}]

    exp_rh, exp_front, x_ref = {}, None, None
    exp_setup = run.setup(**extra)  # the experiments' own w × b channel (not a 2-D slice's)
    experiments = read_experiments(exp, group, exp_setup)
    if experiments:
        if exp_setup != setup:
            notes.append("experiments are analysed, and compared with theory, in the run's real channel")
        notes += setup_notes(experiments)

        def t_ref(x):  # when the theory's front passes x [m]
            return float(front_time(x, exp_setup.drive, *run.K_n, exp_setup.channel, exp_setup.tubes,
                                    run.x0_m, run.t0_s))

        exp_front, x_ref = mean_front([e.front for e in experiments.values()], t_ref)
        if not len(exp_front):
            notes.append(f"not every experiment reaches x_ref = {x_ref:.3f} mm: no mean front to compare")
        exp_front["x_theory_mm"] = theory_front(run, exp_setup, exp_front["t_s"]) * 1e3
        pairs.append(_pair("exp vs theory", exp_front["x_mm"], exp_front["x_theory_mm"]))
        inside = (exp_front["t_s"] >= t[0]) & (exp_front["t_s"] <= t[-1])
        sim_at = np.interp(exp_front["t_s"][inside], t, run.x_m * 1e3)
        pairs.append(_pair("sim vs exp", sim_at, exp_front["x_mm"][inside]))
        exp_rh = {name: analyze_trace(_trace(e.front), e.setup) for name, e in experiments.items()}
        summaries = [trace_summary(rh) for rh in exp_rh.values()]
        estimates += [{"source": f"exp {name}", "setup": experiments[name].setup_label, **s}
                      for name, s in zip(exp_rh, summaries)]
        if len(summaries) > 1:
            labels = {e.setup_label for e in experiments.values()}
            estimates.append({"source": "exp mean ± std", "setup": labels.pop() if len(labels) == 1 else "mixed",
                              **_group_estimate(summaries)})
    tracker = None
    if run.rendering is not None and run.rendering.path is not None and not run.rendering.path.exists():
        notes.append(f"the rendered video run.h5 names ({run.rendering.path}) is not found: the image pipeline's "
                     "rows (sim video, its error against the trace) are left out")
    elif run.rendering is not None:
        tracker, video_summary = _tracker_check(run, setup, **extra)
        estimates.append({"source": "sim video (image pipeline)", **video_summary})
    return Comparison(run, setup, sim_rh, sim_front, exp_rh, exp_front, x_ref,
                      pd.DataFrame(pairs), _estimate_table(estimates), tracker, notes)


def theory_front(run: RunFile, setup: Setup, t) -> np.ndarray:
    """The lumped theory's x(t) [m] for the run's setup and fluid, from (x0_m, t0_s): the
    quasi-steady front, or for a run that carries inertia the balance of frontrheo.inertia
    from rest at x0_m (docs/physics.md "Inertia and entrance")."""
    if run.front_model == "inertia":
        from .inertia import Inertia, integrate

        return integrate(t, setup.drive, *run.K_n, setup.channel, setup.tubes, Inertia(setup.density), run.t0_s,
                         run.x0_m, 0.0)[0]
    return front_position(t, setup.drive, *run.K_n, setup.channel, setup.tubes, run.x0_m, run.t0_s)


def analysis_setup(run: RunFile, **overrides) -> Setup:
    """The setup to analyse ``run`` with: :meth:`RunFile.setup` (quasi-steady, or with the
    liquid's inertia for a run that carries it, as the theory compared), except that a 2-D
    slice (generator "sph-2d") is the run's channel without side walls (``side_walls`` False:
    f = 1 and the entrance of plates, the tubes at the real Q = w b U), for which its trace is
    exact. A recording of the slice's rendered video needs the same setup.
    """
    setup = run.setup(**overrides)
    return replace(setup, side_walls=False) if run.generator == "sph-2d" else setup


def _pair(name: str, data, model) -> dict:
    data, model = np.asarray(data, float), np.asarray(model, float)
    if len(data) < 2:
        return {"pair": name, "mse_mm2": None, "r_squared": None, "n_points": int(len(data))}
    r2, mse = fit_quality(data, model)
    return {"pair": name, "mse_mm2": mse, "r_squared": r2, "n_points": int(len(data))}


def _estimate(source: str, run: RunFile) -> dict:
    K, n = run.K_n
    fluid = run.fluid["model"]
    return {"source": source, "fluid": fluid, "eta_Pa_s": K if fluid == "newtonian" else None,
            "K_Pa_sn": K, "n": n}


#: estimate table column -> (summary key, factor); eta_mPa_s is the Newtonian fit's η of every row,
#: eta_ref_mPa_s (with gamma_ref_1_s) the η a power-law row states, τ_ref/γ̇_ref (analyze's "η =")
ESTIMATE_COLUMNS = {"fluid": ("fluid", None), "eta_mPa_s": ("eta_Pa_s", 1e3), "eta_std_mPa_s": ("eta_std_mPa_s", 1.0),
                    "K_Pa_sn": ("K_Pa_sn", 1.0), "K_std_Pa_sn": ("K_std_Pa_sn", 1.0), "n": ("n", 1.0),
                    "n_std": ("n_std", 1.0), "r_squared": ("r_squared", 1.0), "mse_mm2": ("mse_mm2", 1.0),
                    "eta_segments_mPa_s": ("eta_segments_mean_Pa_s", 1e3),
                    "eta_ref_mPa_s": ("eta_ref_Pa_s", 1e3), "gamma_ref_1_s": ("gamma_ref_1_s", 1.0)}
#: the columns of a power law's own η, left empty in a row read as Newtonian
POWER_LAW_ONLY = ("eta_ref_mPa_s", "gamma_ref_1_s")


def _estimate_table(rows: list[dict]) -> pd.DataFrame:
    out = []
    for r in rows:
        row = {"source": r["source"], "setup": r.get("setup", "run")}
        for col, (key, factor) in ESTIMATE_COLUMNS.items():
            v = r.get(key) if col not in POWER_LAW_ONLY or r.get("fluid") == "power-law" else None
            row[col] = v if factor is None or v is None else v * factor
        out.append(row)
    return pd.DataFrame(out)


def _group_estimate(summaries: list[dict]) -> dict:
    """Replicate mean ± std in the summary's keys (SI), for :func:`_estimate_table`."""
    s = estimate_stats(summaries)
    return {"fluid": s["fluid"], "eta_Pa_s": _scale(s["eta_mPa_s"], 1e-3), "eta_std_mPa_s": s["eta_std_mPa_s"],
            "K_Pa_sn": s["K_Pa_sn"], "K_std_Pa_sn": s["K_std_Pa_sn"], "n": s["n"], "n_std": s["n_std"],
            "r_squared": s["r_squared"], "eta_segments_mean_Pa_s": _scale(s["eta_segments_mPa_s"], 1e-3)}


def _scale(v, factor):
    return None if v is None else v * factor


def _trace(front: pd.DataFrame) -> FrontTrace:
    t = front["t_s"].to_numpy(float)
    err = front["x_err_mm"].to_numpy(float) * 1e-3 if "x_err_mm" in front else np.zeros_like(t)
    frame = front["frame"].to_numpy() if "frame" in front else np.arange(len(t))
    return FrontTrace(frame, t, front["x_mm"].to_numpy(float) * 1e-3, err)


def _tracker_check(run: RunFile, setup: Setup, **extra) -> tuple[dict, dict]:
    """Run the image pipeline on the run's rendered video; its error against the trace."""
    r = run.rendering
    video_setup = analysis_setup(run, fps=r.fps, inlet_offset=r.inlet_offset_m, scale=r.px_per_m, **extra)
    if r.path is not None:
        analysis = analyze_video(r.path, video_setup)
    else:
        from .synthetic import write_video

        with tempfile.TemporaryDirectory() as tmp:
            video = write_video(Path(tmp) / "frames.tif", read_video_frames(run.source), r.fps)
            analysis = analyze_video(video, video_setup)
    tr = analysis.rheology.trace
    t = tr.t + r.t0_s
    inside = (t >= run.t_s[0]) & (t <= run.t_s[-1])
    err_px = (tr.x[inside] - np.interp(t[inside], run.t_s, run.x_m)) * analysis.px_per_m
    summ = trace_summary(analysis.rheology)
    return {"video": str(r.path) if r.path else "run.h5:/video/frames", "frames_compared": int(inside.sum()),
            "rms_px": float(np.sqrt(np.mean(err_px**2))), "bias_px": float(np.mean(err_px)),
            "max_abs_px": float(np.max(np.abs(err_px))), "px_per_mm": analysis.px_per_m * 1e-3,
            "scale_source": analysis.scale_source, "fluid": summ["fluid"],
            "eta_mPa_s": _scale(summ.get("eta_Pa_s"), 1e3), "K_Pa_sn": summ.get("K_Pa_sn"),
            "n": summ.get("n")}, summ


def write_comparison(comp: Comparison, out: str | Path) -> Path:
    """comparison.csv (pairs), estimates.csv, sim_front.csv, sim_segments.csv, with
    experiments exp_front.csv and exp_segments.csv (each analysed at its recorded setup),
    comparison.json and compare.png; atomically."""
    from .compare_report import compare_figure
    from .output import write_json
    from .results_folder import atomic_folder

    out = Path(out)
    with atomic_folder(out, "compare", inputs=[comp.run.source]) as tmp:
        comp.pairs.to_csv(tmp / "comparison.csv", index=False, float_format="%.6g")
        comp.estimates.to_csv(tmp / "estimates.csv", index=False, float_format="%.6g")
        comp.sim_front.to_csv(tmp / "sim_front.csv", index=False, float_format="%.8g")
        comp.sim.segments.to_csv(tmp / "sim_segments.csv", index=False, float_format="%.6g")
        if comp.exp:
            comp.exp_front.to_csv(tmp / "exp_front.csv", index=False, float_format="%.8g")
            exp_segments = pd.concat([rh.segments.assign(experiment=name) for name, rh in comp.exp.items()])
            exp_segments.to_csv(tmp / "exp_segments.csv", index=False, float_format="%.6g")
        write_json(tmp / "comparison.json", _document(comp))
        compare_figure(comp, tmp / "compare.png")
    return out


def _document(comp: Comparison) -> dict:
    run = comp.run
    return {"software": "frontrheo", "version": __version__, "run": str(run.source),
            "generator": run.generator, "generator_version": run.version, "inputs": comp.setup.describe(),
            "fluid": run.fluid, "experiments": list(comp.exp), "x_ref_mm": comp.x_ref_mm,
            "pairs": records(comp.pairs), "estimates": records(comp.estimates), "tracker": comp.tracker,
            "notes": comp.notes}


def format_comparison(comp: Comparison, out: Path | None = None) -> str:
    """The terminal table."""
    run, s = comp.run, comp.setup
    lines = [f"frontrheo compare — {run.source} ({run.generator} {run.version}): b = {s.height * 1e6:g} µm, "
             f"w = {s.width * 1e3:g} mm, ΔP = {s.pressure:g} Pa, ΔP + p_c = {s.drive:.4g} Pa, {_fluid_text(run)}",
             f"  {'pair':<16} {'MSE mm²':>11} {'R²':>12} {'points':>7}"]
    for _, p in comp.pairs.iterrows():
        lines.append(f"  {p['pair']:<16} {_num(p['mse_mm2'], '.4g'):>11} {_num(p['r_squared'], '.8f'):>12} "
                     f"{p['n_points']:>7}")
    setups = comp.exp and (comp.estimates["setup"] != "run").any()  # a column where an experiment's differs
    head = f"{'setup':<16} " if setups else ""
    power_law = (comp.estimates["fluid"] == "power-law").any()
    ref_head = f" {'η(γ̇_ref) mPa·s':>15} {'γ̇_ref 1/s':>10}" if power_law else ""
    lines.append(f"  {'estimate':<28} {head}{'fluid':<10} {'η_N mPa·s':>9} "
                 f"{'K Pa·sⁿ':>10} {'n':>7}{ref_head} {'R²':>10}")
    for _, e in comp.estimates.iterrows():
        at = f"{e['setup']:<16} " if setups else ""
        ref = f" {_num(e['eta_ref_mPa_s'], '.4f'):>15} {_num(e['gamma_ref_1_s'], '.4g'):>10}" if power_law else ""
        lines.append(f"  {e['source']:<28} {at}{str(e['fluid']):<10} {_num(e['eta_mPa_s'], '.4f'):>9} "
                     f"{_num(e['K_Pa_sn'], '.4g'):>10} {_num(e['n'], '.4f'):>7}{ref} {_num(e['r_squared'], '.6f'):>10}")
    lines.append("  (η_N: the Newtonian fit's η" + ("; η(γ̇_ref) = τ_ref/γ̇_ref: a power law's η at its reference "
                 "shear rate, the η that analyze states for it)" if power_law else ")"))
    if comp.tracker is not None:
        tk = comp.tracker
        lines.append(f"  image pipeline on the rendered video: RMS {tk['rms_px']:.3f} px, bias {tk['bias_px']:+.3f} px, "
                     f"max {tk['max_abs_px']:.3f} px over {tk['frames_compared']} frames")
    lines.extend(f"  note: {n}" for n in comp.notes)
    if out is not None:
        lines.append(f"  written: {out}/ (comparison.csv, estimates.csv, sim_front.csv, sim_segments.csv, "
                     f"{'exp_front.csv, exp_segments.csv, ' if comp.exp else ''}comparison.json, compare.png)")
    return "\n".join(lines)


def _fluid_text(run: RunFile) -> str:
    K, n = run.K_n
    return f"Newtonian η = {K * 1e3:g} mPa·s" if run.fluid["model"] == "newtonian" else f"power law K = {K:g} Pa·sⁿ, n = {n:g}"


def _num(v, fmt: str) -> str:
    return "–" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, fmt)
