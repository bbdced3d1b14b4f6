"""The front trackers the tracking benchmarks compare, each at its settings (:data:`METHODS`), and
how one tracking is scored against the rendered truth (:func:`score`): front error, coverage,
gross losses and the η it gives (``pipelines/tracking_speed_accuracy.py``,
``pipelines/tracking_failure_map.py``)."""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from frontrheo.analysis import analyze_trace
from frontrheo.baselines import track_profile, track_thesis_mog2
from frontrheo.calibration import find_channel
from frontrheo.config import Setup
from frontrheo.errors import FrontrheoError
from frontrheo.kinematics import FrontTrace
from frontrheo.tracking import TrackerSettings, TrackResult, track_front

#: a reported position farther than this from the truth [px] is a gross error (front lost)
GROSS_PX = 8.0
#: fraction of the frames with the front in view that must carry a position
MIN_COVERAGE = 0.9
#: η within this [%] of the truth, and no gross error, and the coverage: the method passes
ETA_TOL_PCT = 2.0


@dataclass(frozen=True)
class Method:
    """A tracker at one setting: ``track(frames, direction)`` → TrackResult."""

    name: str
    family: str
    track: Callable[[Iterable[np.ndarray], str], TrackResult]


def _with_band(tracker, **settings):
    """A tracker that gets the channel band found on the first frame."""
    def track(frames, direction):
        frames = iter(frames)
        first = next(frames)
        return tracker(itertools.chain([first], frames), direction=direction, band=find_channel(first), **settings)
    return track


def _project(**settings):
    return lambda frames, direction: track_front(frames, TrackerSettings(direction=direction, **settings))


METHODS = (
    Method("thesis full", "thesis", lambda frames, direction: track_thesis_mog2(frames, direction)),
    Method("thesis full /2", "thesis", lambda frames, direction: track_thesis_mog2(frames, direction, downscale=2)),
    Method("thesis band", "thesis", _with_band(track_thesis_mog2)),
    Method("project ds1", "project", _project(downscale=1)),
    Method("project ds2", "project", _project(downscale=2)),
    Method("project ds4", "project", _project(downscale=4)),
    Method("project ds2 coarse", "project", _project(downscale=2, refine=False)),
    Method("profile band", "profile", _with_band(track_profile)),
    Method("profile axis", "profile", _with_band(track_profile, axis_frac=0.3)),
    Method("profile band whole-px", "profile", _with_band(track_profile, subpixel=False)),
)


def score(result: TrackResult | None, truth_px: np.ndarray, width_px: int, setup: Setup, px_per_m: float,
          fps: float, eta: float) -> dict:
    """Accuracy of one tracking against the truth.

    ``truth_px`` is the rendered leading edge of every frame [px from the inlet-side
    edge, NaN out of view]. Errors are taken over the frames with the front between 6 px
    and ``width_px`` − 16 px (the project's tracker stops ~10 px before the far edge).
    The method's own positions become a trace (t = frame/fps, x = inlet offset +
    x_px/px_per_m) for :func:`analyze_trace`, whose Newtonian η is scored. ``lost`` is a
    gross error (> GROSS_PX, also where the front is not in view) or coverage below
    MIN_COVERAGE; ``passed`` is not lost with |η error| ≤ ETA_TOL_PCT.
    """
    window = np.flatnonzero((truth_px >= 6) & (truth_px <= width_px - 16))
    out = dict(rms_px=np.nan, bias_px=np.nan, max_err_px=np.nan, coverage=0.0, gross=0, points=0,
               eta_mPa_s=np.nan, eta_err_pct=np.nan, lost=True, passed=False, note="")
    if result is None:
        out["note"] = "no trace"
        return out
    err_all = result.x_px - truth_px[result.frame]
    gross = int(np.sum(~(np.abs(err_all) <= GROSS_PX)))  # NaN truth (front out of view) counts
    inside = np.isin(result.frame, window)
    err = err_all[inside]
    out.update(points=int(len(result.frame)), gross=gross, coverage=float(inside.sum() / max(len(window), 1)))
    if err.size:
        out.update(rms_px=float(np.sqrt(np.mean(err**2))), bias_px=float(np.mean(err)),
                   max_err_px=float(np.max(np.abs(err))))
    trace = FrontTrace(result.frame, result.frame / fps, setup.edge_offset + result.x_px / px_per_m,
                       result.x_err_px / px_per_m)
    try:
        est = analyze_trace(trace, setup).fits["newtonian"].params["eta"]
    except FrontrheoError as exc:
        out["note"] = f"analysis failed: {exc}"
        est = np.nan
    out.update(eta_mPa_s=est * 1e3, eta_err_pct=100.0 * (est / eta - 1.0))
    out["lost"] = bool(gross > 0 or out["coverage"] < MIN_COVERAGE)
    out["passed"] = bool(not out["lost"] and abs(out["eta_err_pct"]) <= ETA_TOL_PCT)
    return out


def run_method(method: Method, frames: Iterable[np.ndarray], direction: str) -> tuple[TrackResult | None, str]:
    """The method's result, or None and the reason it raised."""
    try:
        return method.track(frames, direction), ""
    except FrontrheoError as exc:
        return None, str(exc)
