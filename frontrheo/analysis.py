"""From a recording (or any x(t) trace) to the fluid's rheology, and its summary.

:func:`analyze_video` surveys and tracks the front, scales it to mm from the inlet
(:mod:`frontrheo.recording_scale`) and hands the trace to :func:`analyze_trace`, which the
simulation comparison uses unchanged: segmented velocity, the global fits, the choice
between a Newtonian and a power-law description, the per-segment stress / shear rates /
viscosity (:mod:`frontrheo.segment_table`) and the inertia and capillary checks. What they
return is in :mod:`frontrheo.analysis_result`; :func:`summary` and :func:`trace_summary`
turn it, with its uncertainty budget (:mod:`frontrheo.uncertainty`), into summary.json.
"""
from __future__ import annotations

import logging
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from . import __version__
from .analysis_result import Analysis, Rheology
from .capillary import capillary_check
from .config import Setup
from .errors import SetupError, TrackingError
from .inertia import Inertia
from .inertia_check import check_inertia, inertia_needed
from .jsonable import jsonable
from .kinematics import FrontTrace, segment_velocities
from .recording_scale import frame_rate, image_scale, inlet_px, view_notes
from .rheology import apparent_shear_rate, rabinowitsch_mooney
from .segment_table import channel_drop, segment_table
from .survey import survey
from .tracking import TrackerSettings, track_front
from .uncertainty import budget as trace_budget, budget_of
from .video import open_frames, prefetch

if TYPE_CHECKING:
    from .fitting import FitResult

log = logging.getLogger(__name__)

#: the most segments a trace is cut into
MAX_SEGMENTS = 2000
#: a front fit that leaves more than this share of the trace's variance unexplained (R² below 1 − it),
#: with residuals more than MISFIT_REFUSED times the positions' errors, does not describe the trace: it is
#: failed, its η or K not reported (below R² = 0.99 one is warned about; a trace within its noise is not refused)
UNEXPLAINED_REFUSED = 0.1
MISFIT_REFUSED = 3.0
#: a reported fit whose residuals exceed this many times the positions' errors is warned about, whatever
#: its R² (a front that pinned for a few frames, a dropped frame: R² 0.998–0.99994 and 50–280×)
MISFIT_WARNED = 5.0
#: n = m/(1 − m) of the front exponent is reported only where the tube's share of the resistance is below this
EXPONENT_TUBE_SHARE = 0.1


def analyze_video(path: str | Path, setup: Setup, settings: TrackerSettings | None = None,
                  progress: Callable[[int, int], None] | None = None) -> Analysis:
    """Track the front in the recording at ``path`` and analyse it.

    The recording is first surveyed (:func:`frontrheo.survey.survey`: how to turn it, the
    walls, the direction, where the liquid starts), so that an impossible setup (no walls
    and no ``--scale``) stops before the tracking. ``progress(frame, total)`` is called
    for every frame read.
    """
    source = open_frames(path)
    fps, fps_source = frame_rate(source.fps, setup.fps)
    settings = settings or TrackerSettings()
    started = time.perf_counter()
    look = survey(source, settings.warmup, setup.liquid, setup.direction, setup.roi)
    px_per_m, scale_source = image_scale(look.band, setup)
    settings = replace(settings, direction=look.direction or "auto", liquid=setup.liquid,
                       inlet_px=inlet_px(look, setup, px_per_m), wet_until=look.wet_until,
                       inlet_beyond_edge=setup.inlet_offset is not None and setup.inlet_offset >= 0, axis=look.view.axis)
    tick = (lambda k: progress(k, source.n_frames)) if progress else None
    # turned in the decoder's thread, beside the tracking
    frames = prefetch(map(look.view, source.frames(colour=look.view.channel is not None)))
    try:
        track = track_front(frames, settings, band=look.band, progress=tick)
    except TrackingError as exc:
        hint = None if "--liquid" in str(exc) else look.sign_hint(setup.liquid)
        said = [s for s in (look.several_channels(), hint) if s]
        if not said:
            raise
        raise TrackingError(f"{'; '.join(said)}; what was seen there: {exc}") from None
    elapsed = time.perf_counter() - started
    number = np.asarray(source.numbers)[track.frame]  # frame numbers: a dropped frame leaves its gap
    t = number / fps
    if track.inlet_px is None:
        x = setup.edge_offset + track.x_px / px_per_m
    else:
        x = (track.x_px - track.inlet_px) / px_per_m
    trace = FrontTrace(number, t, x, track.x_err_px / px_per_m)
    rheology = analyze_trace(trace, setup)
    rheology.notes.extend(view_notes(look, track, setup))
    if source.truncated:
        rheology.notes.append(f"recording truncated: read {source.frames_read} of {source.n_frames} frames")
    if source.renumbered:
        rheology.notes.append(f"{source.renumbered} of {source.frames_read} frames carry a frame number other than "
                              "their place in the recording (missing images or dropped frames): times come from "
                              "the frame numbers")
        log.warning(rheology.notes[-1])
    rheology.notes.append(f"trace ended: {track.end_reason}")
    return Analysis(Path(path), rheology, track, px_per_m, scale_source, fps, fps_source,
                    track.frames_read / max(elapsed, 1e-9), source.truncated, look)


def analyze_trace(trace: FrontTrace, setup: Setup) -> Rheology:
    """Segments, rheology and fits of a front trace (SI, x from the inlet)."""
    from .fitting import fit_flow_curve, fit_front_exponent
    if len(trace) < 5:
        raise TrackingError(f"only {len(trace)} front positions: too few to analyse")
    if np.any(np.diff(trace.t) <= 0):
        raise TrackingError("trace times must increase")
    notes: list[str] = []
    n_segments = float(np.ptp(trace.x)) / setup.segment
    if n_segments > MAX_SEGMENTS:
        raise SetupError(f"segment {setup.segment * 1e3:.4g} mm cuts the {np.ptp(trace.x) * 1e3:.4g} mm trace into "
                         f"{n_segments:.3g} segments, more than {MAX_SEGMENTS}: choose a longer --segment")
    segs = segment_velocities(trace, setup.segment)
    if len(segs) == 0:
        notes.append(f"the front covers no full {setup.segment * 1e3:g} mm segment: no segmented velocity")
    fits: dict[str, FitResult] = {"exponent": fit_front_exponent(trace, setup.channel, setup.tubes)}
    if setup.drive is None:
        notes.append("no inlet pressure given: τ_w and η need --pressure (or --surface-tension and --contact-angle "
                     "for capillary filling); reporting x(t), v and γ̇_a only")
        table = segment_table(segs, setup, None, 1.0, 0.0)
        return Rheology(trace, setup, table, fits, None, "no pressure given", notes)
    front_fits, inertia = _front_fits(trace, setup)
    front_fits = {k: _refused_if_poor(f, trace) for k, f in front_fits.items()}
    fits.update({k: front_fits[k] for k in ("newtonian", "power_law")})
    fluid, reason = _choose_fluid(setup.fluid, fits["power_law"])
    key = "newtonian" if fluid == "newtonian" else "power_law"
    fit = fits[key]
    if inertia is not None:  # the quasi-steady fit beside, to say how far off it would be
        fits[key + "_quasi_steady"] = front_fits[key + "_quasi_steady"]
    n_split, n_err = (1.0, 0.0) if fluid == "newtonian" else (fit.params["n"], fit.stderr["n"])
    if not fit.failed and not fit.r_squared > 0.99:
        notes.append(f"poor fit of the {fit.name} model to x(t) (R² = {fit.r_squared:.3f}): "
                     "check the setup (pressure, tube, geometry) and the tracked frame in report.png")
        log.warning(notes[-1])
    elif not fit.failed and (misfit := _misfit(fit, trace)) > MISFIT_WARNED:
        notes.append(f"warning: the {fit.name} fit misses the tracked front by {misfit:.3g}× the "
                     f"positions' errors (rms {np.sqrt(fit.mse) * 1e6:.3g} µm): x(t) departs from the model "
                     "somewhere (a front that pinned or stalled, a dropped or repeated frame, a setup that does "
                     "not hold over the window) and the stated uncertainties assume it holds: check x(t) in report.png")
    drop = channel_drop(setup, fit, inertia, trace)
    table = segment_table(segs, setup, fluid, n_split, n_err, drop)
    if len(table) >= 3:
        fits["flow_curve"] = fit_flow_curve(table["gamma_a_1_s"], table["tau_w_Pa"],
                                            table["gamma_a_err_1_s"] / table["gamma_a_1_s"],
                                            table["tau_w_err_Pa"] / table["tau_w_Pa"])
    else:
        notes.append("fewer than 3 segments: no flow-curve fit")
    notes.extend(_fit_notes(fits))
    checks, check_notes = _model_checks(setup, trace, fit, fits.get(key + "_quasi_steady"))
    notes.extend(check_notes)
    return Rheology(trace, setup, table, fits, fluid, reason, notes, checks)


def _front_fits(trace: FrontTrace, setup: Setup) -> tuple[dict[str, FitResult], Inertia | None]:
    """The Newtonian and power-law front fits ("newtonian", "power_law") and the inertia
    they model: quasi-steady, or with the liquid's inertia and the entrance losses where
    :func:`frontrheo.inertia_check.inertia_needed` finds they matter (along the Newtonian
    quasi-steady front, or the power law's where the Newtonian fit failed), started from the
    quasi-steady fits, which are kept beside ("newtonian_quasi_steady", "power_law_quasi_steady")."""
    from .fitting import fit_newtonian_front, fit_power_law_front

    drive, channel, tubes = setup.drive, setup.channel, setup.tubes
    newtonian = fit_newtonian_front(trace, drive, channel, tubes)
    power_law = fit_power_law_front(trace, drive, channel, tubes, K0=newtonian.params["eta"])
    judge = power_law if newtonian.failed else newtonian  # a quasi-steady fit that describes the front
    inertia = None if judge.failed or setup.front_model == "quasi-steady" else \
        inertia_needed(setup, trace.t, judge.curve, *_fluid_params(judge))
    if inertia is None:
        return {"newtonian": newtonian, "power_law": power_law}, None
    K0, n0 = (newtonian.params["eta"], 1.0) if power_law.failed else (power_law.params["K"], power_law.params["n"])
    return {"newtonian": fit_newtonian_front(trace, drive, channel, tubes, inertia),
            "power_law": fit_power_law_front(trace, drive, channel, tubes, K0=K0, n0=n0, inertia=inertia),
            "newtonian_quasi_steady": newtonian, "power_law_quasi_steady": power_law}, inertia


def _refused_if_poor(fit: FitResult, trace: FrontTrace) -> FitResult:
    """``fit``, failed where it explains too little of ``trace`` and misses it by more than its
    errors (:data:`UNEXPLAINED_REFUSED`, :data:`MISFIT_REFUSED`): a stalled or lost front, a wrong setup."""
    if fit.failed or fit.r_squared >= 1.0 - UNEXPLAINED_REFUSED or (misfit := _misfit(fit, trace)) <= MISFIT_REFUSED:
        return fit
    return replace(fit, failed=f"R² = {fit.r_squared:.3f}, below {1.0 - UNEXPLAINED_REFUSED:g}, residuals {misfit:.3g}× "
                              "the positions' errors: the model does not describe the tracked x(t); check the "
                              "tracked front in report.png and the setup (pressure, tube, geometry)")


def _misfit(fit: FitResult, trace: FrontTrace) -> float:
    """The fit's rms residual over the positions' median error."""
    err = float(np.median(trace.x_err))
    return float(np.sqrt(fit.mse) / err) if err > 0 else np.inf


def _model_checks(setup: Setup, trace: FrontTrace, fit: FitResult,
                  quasi_steady: FitResult | None) -> tuple[dict, list[str]]:
    """The summary keys and notes of the checks on the chosen front fit: how much inertia
    and the entrance matter (:func:`frontrheo.inertia_check.check_inertia`, beside the
    ``quasi_steady`` fit where there is one) and whether capillarity does
    (:func:`frontrheo.capillary.capillary_check`, at the fit's fastest front and wall viscosity)."""
    checks: dict = {}
    notes: list[str] = []
    if not fit.failed:
        K, n = _fluid_params(fit)
        check = check_inertia(setup, trace.t, fit.curve, K, n, None if quasi_steady is None or quasi_steady.failed
                              else _fluid_params(quasi_steady), modelled=quasi_steady is not None)
        checks.update(check.summary())
        notes.extend(check.notes())
        u_max = float(np.max(np.abs(np.gradient(fit.curve(trace.t), trace.t))))
        eta_wall = K * (rabinowitsch_mooney(apparent_shear_rate(u_max, setup.height), n)) ** (n - 1)
        cap_notes, cap = capillary_check(setup, float(eta_wall), u_max)
    else:
        cap_notes, cap = capillary_check(setup, None, None)
    checks.update(cap)
    notes.extend(cap_notes)  # warnings among them stay in the summary, not the log (compare and batch print only failures)
    return checks, notes


def _fluid_params(fit: FitResult) -> tuple[float, float]:
    """(K, n) of a front fit (K = η, n = 1 for the Newtonian one)."""
    return (fit.params["eta"], 1.0) if "eta" in fit.params else (fit.params["K"], fit.params["n"])


def _fit_notes(fits: dict[str, FitResult]) -> list[str]:
    """A warning for each failed fit (its values are left out of the summary) and the
    fits' own caveats."""
    notes = []
    for key, f in fits.items():
        if f.failed:  # a quasi-steady fit beside one with inertia is named so: the reported fit is the other
            name = f"{f.name} (quasi-steady, beside the one with inertia)" if key.endswith("_quasi_steady") else f.name
            notes.append(f"the {name} fit failed ({f.failed}): its values are not reported")
            if f.name != "front exponent":  # undefined on tube-dominated fronts, where nobody needs it
                log.warning(notes[-1])
        notes.extend(f"{f.name}: {n}" for n in f.notes)
    return notes


def _choose_fluid(requested: str, power_law: FitResult) -> tuple[str, str]:
    if requested != "auto":
        return requested, "as requested"
    if power_law.failed:
        return "newtonian", f"the power-law front fit failed ({power_law.failed})"
    n, err = power_law.params["n"], power_law.stderr["n"]
    if not np.isfinite(err):
        err = 0.0
    if abs(n - 1.0) <= max(3.0 * err, 0.03):
        return "newtonian", f"power-law front fit gives n = {n:.3f} ± {err:.3f}, consistent with 1"
    return "power-law", f"power-law front fit gives n = {n:.3f} ± {err:.3f}, not 1"


def summary(analysis: Analysis) -> dict:
    """The summary.json content: inputs with units, estimates with errors and their
    uncertainty budget (the recording's scale, frame rate and inlet among its inputs), fit
    quality."""
    rh = analysis.rheology
    out = {
        "software": "frontrheo", "version": __version__,
        "recording": str(analysis.source),
        "inputs": rh.setup.describe(),
        "frames": int(analysis.track.frames_read), "frames_tracked": int(len(rh.trace)),
        "fps": analysis.fps, "fps_source": analysis.fps_source,
        "px_per_mm": analysis.px_per_m * 1e-3, "scale_source": analysis.scale_source,
        "direction": analysis.direction,
        "view": analysis.survey.view.describe() if analysis.survey else None,
        "inlet": {"px_from_edge": analysis.track.inlet_px, "source": analysis.track.inlet_source},
        "frames_per_s_analysed": analysis.frames_per_s,
        "truncated": analysis.truncated,
    }
    out.update(trace_summary(rh, budget_of(analysis)))
    return out


def trace_summary(rh: Rheology, budget=None) -> dict:
    """Global estimates of a :class:`Rheology` with units in the keys (NaN → None), with the
    uncertainty ``budget`` (:mod:`frontrheo.uncertainty`; None: the trace's own, whose
    inputs are the setup's)."""
    budget = budget if budget is not None else trace_budget(rh)
    f = {k: v for k, v in rh.fits.items() if not v.failed}  # a failed fit's numbers are not results
    out: dict = {"fluid": rh.fluid, "fluid_reason": rh.fluid_reason, "segments": int(len(rh.segments)),
                 "failed_fits": {v.name: v.failed for v in rh.fits.values() if v.failed}}
    if "newtonian" in f:
        nf = f["newtonian"]
        out.update(eta_Pa_s=nf.params["eta"], eta_stderr_Pa_s=nf.stderr["eta"],
                   newtonian_r_squared=nf.r_squared, newtonian_mse_mm2=nf.mse * 1e6)
    if "power_law" in f:
        pf = f["power_law"]
        out.update(K_Pa_sn=pf.params["K"], K_stderr_Pa_sn=pf.stderr["K"], n=pf.params["n"],
                   n_stderr=pf.stderr["n"], power_law_r_squared=pf.r_squared,
                   power_law_mse_mm2=pf.mse * 1e6, **_reference_keys("", pf))
    for key, name in (("newtonian_quasi_steady", "eta"), ("power_law_quasi_steady", "K")):
        if key in f:  # beside a fit with inertia
            q = f[key]
            out.update({f"{name}_quasi_steady_{'Pa_s' if name == 'eta' else 'Pa_sn'}": q.params[name],
                        "quasi_steady_r_squared": q.r_squared})
            if name == "K":
                out["n_quasi_steady"] = q.params["n"]
    if "flow_curve" in f:
        ff = f["flow_curve"]
        out.update(flow_curve_K_Pa_sn=ff.params["K"], flow_curve_K_stderr_Pa_sn=ff.stderr["K"],
                   flow_curve_n=ff.params["n"], flow_curve_n_stderr=ff.stderr["n"],
                   flow_curve_r_squared=ff.r_squared, **_reference_keys("flow_curve_", ff))
    if "exponent" in f:
        ef = f["exponent"]
        regime = ef.params["tube_share"] <= EXPONENT_TUBE_SHARE  # n = m/(1 − m) holds without a tube only
        out.update(exponent_m=ef.params["m"], exponent_m_stderr=ef.stderr["m"],
                   exponent_n=ef.params["n"] if regime else None,
                   exponent_n_stderr=ef.stderr["n"] if regime else None,
                   exponent_tube_share=ef.params["tube_share"], exponent_r_squared=ef.r_squared)
        if rh.setup.capillary_filling:
            m, m_err = ef.params["m"], ef.stderr["m"]
            washburn = abs(m - 0.5) <= max(3 * m_err, 0.02)  # x² = W t holds only for m = ½
            out.update(washburn_coefficient_m2_s=ef.params["A"] ** 2 if washburn else None,
                       washburn_coefficient_stderr_m2_s=2 * ef.params["A"] * ef.stderr["A"] if washburn else None)
    if rh.model_fit is not None and not rh.model_fit.failed:
        out.update(r_squared=rh.model_fit.r_squared, mse_mm2=rh.model_fit.mse * 1e6)
    if "eta_mPa_s" in rh.segments and len(rh.segments):
        eta = rh.segments["eta_mPa_s"].to_numpy() * 1e-3
        out.update(eta_segments_mean_Pa_s=float(np.mean(eta)),
                   eta_segments_std_Pa_s=float(np.std(eta, ddof=1)) if len(eta) > 1 else None)
    out.update(rh.checks)
    if budget is not None:
        out.update(budget.summary())
    out["notes"] = list(rh.notes)
    return jsonable(out)


def _reference_keys(prefix: str, fit: FitResult) -> dict:
    """The power law's stress and viscosity at its reference shear rate (the geometric mean
    of the measured wall shear rates), far better determined than K, the stress at 1 1/s."""
    g, tau, err = fit.params["gamma_ref"], fit.params["tau_ref"], fit.stderr["tau_ref"]
    return {f"{prefix}gamma_ref_1_s": g, f"{prefix}tau_ref_Pa": tau, f"{prefix}tau_ref_stderr_Pa": err,
            f"{prefix}eta_ref_Pa_s": tau / g, f"{prefix}eta_ref_stderr_Pa_s": err / g}
