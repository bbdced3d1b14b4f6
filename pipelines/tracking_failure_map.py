"""Failure maps of front trackers: where η stays within 2 % and the front is never lost.

From a good baseline recording (:data:`BASE`: 400×160 px at 100 px/mm, a 1 mm channel
100 px across, contrast 80 grey levels over sensor noise σ = 4, a water front at
:data:`BASE_SPEED` px/frame driven through a long tube so that its speed is nearly
constant across the view), one condition at a time is made worse:

* contrast (dry − liquid, grey levels) against sensor noise σ, a 2-D grid;
* front speed [px/frame], from far below 0.1 to far above 10 (the frame rate changes);
* lamp flicker (relative amplitude of the gain);
* camera jitter [px rms];
* drifting dust (specks crossing the view at ~3 px/frame, ahead of the front);
* JPEG quality of every frame (the MJPG codec's loss; frames stay in memory).

Every method of :data:`METHODS` tracks every recording; a point passes when the front
is never lost (no position off by more than 8 px, ≥ 90 % of the in-view frames tracked)
and |η − η_true| ≤ 2 % (:func:`tracking_speed_accuracy.score`). The edge of a method on
an axis is the last passing value before the first failure, scanning from benign to
harsh. Writes ``tracking_failure_map.csv`` (every point), ``tracking_failure_edges.csv``
and ``tracking_failure_map.png`` (a grid of panels, one row per method).

    python pipelines/tracking_failure_map.py [--quick] [--out results/bench] [--jobs 2]
"""
from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from frontrheo.config import build_setup
from frontrheo.synthetic import Look, render_frames
from frontrheo.theory import front_position, front_velocity
from tracking_speed_accuracy import METHODS as ALL_METHODS, machine, run_method, score

BASE = Look(width_px=400, height_px=160, px_per_m=100e3, inlet_offset=0.5e-3, dust=10, noise=4.0)
#: water in a 150 µm channel at 400 Pa through 5 cm of 125 µm tube: L_eq = 133 mm ≫ the 4 mm view
SETUP = build_setup({"height": "150um", "pressure": "400Pa", "tube": ["5cm:125um"], "inlet_offset": "0.5mm"})
ETA = 1e-3  # Pa·s
BASE_SPEED = 3.0  # px/frame
ENTRY_FRAME = 15  # dry frames before the front enters the view
#: fronts slower than this [px/frame] are recorded over SLOW_TRAVEL_PX only (10 000 frames at 0.01 px/frame)
FULL_VIEW_SPEED = 0.5
SLOW_TRAVEL_PX = 100
METHODS = tuple(m for m in ALL_METHODS if m.name in ("thesis full", "project ds2", "profile band", "profile axis"))

#: 1-D axes: Look field (or "speed"), values from benign to harsh, quick subset
AXES: dict[str, tuple[str, tuple, tuple]] = {
    "speed_slow": ("speed", (3.0, 1.0, 0.3, 0.1, 0.05, 0.02, 0.01), (3.0, 0.3)),
    "speed_fast": ("speed", (3.0, 6.0, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0, 80.0), (3.0, 30.0)),
    "flicker": ("flicker", (0.0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.08, 0.12, 0.2), (0.0, 0.08)),
    "jitter_px": ("jitter_px", (0.0, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0), (0.0, 1.0)),
    "drifting_dust": ("drifting_dust", (0, 5, 10, 20, 40, 80, 160, 320), (0, 80)),
    "jpeg_quality": ("jpeg_quality", (95, 80, 60, 40, 25, 15, 10, 5, 2), (95, 10)),
}
CONTRASTS = (80.0, 40.0, 20.0, 10.0, 6.0, 4.0, 2.5)  # grey levels, benign to harsh
NOISES = (1.0, 2.0, 4.0, 8.0, 16.0)  # grey levels rms
QUICK_CONTRASTS, QUICK_NOISES = (80.0, 6.0), (4.0,)


@dataclass(frozen=True)
class Case:
    """One recording of the map: the axis, its value, and the look and speed it gives."""

    axis: str
    value: float
    look: Look
    speed: float  # px/frame at the view's inlet-side edge


def make_case(axis: str, value) -> Case:
    """The baseline with one condition changed; axis "contrast" takes (contrast, noise)."""
    look, speed = BASE, BASE_SPEED
    if axis == "contrast":
        contrast, noise = value
        look = BASE.with_(liquid=BASE.dry - contrast, noise=noise,
                          meniscus_rim=BASE.meniscus_rim * contrast / (BASE.dry - BASE.liquid))
    else:
        field = AXES[axis][0]
        if field == "speed":
            speed = float(value)
        else:
            look = BASE.with_(**{field: value})
    return Case(axis, value, look, speed)


def cases(quick: bool) -> list[Case]:
    out = [make_case("contrast", (c, n)) for n in (QUICK_NOISES if quick else NOISES)
           for c in (QUICK_CONTRASTS if quick else CONTRASTS)]
    for axis, (_, values, quick_values) in AXES.items():
        out += [make_case(axis, v) for v in (quick_values if quick else values)]
    return out


def recording(case: Case):
    """Frames (list of uint8 arrays), the rendered leading edge of each [px, NaN out of
    view] and the frame rate [frames/s] of a case.

    The front enters the view at frame ENTRY_FRAME and crosses it; one slower than
    FULL_VIEW_SPEED is followed over its first SLOW_TRAVEL_PX (1 mm) only.
    """
    look = case.look
    v0 = float(front_velocity(look.inlet_offset, SETUP.drive, ETA, 1.0, SETUP.channel, SETUP.tubes))
    fps = v0 * look.px_per_m / case.speed
    travel = look.width_px if case.speed >= FULL_VIEW_SPEED else SLOW_TRAVEL_PX
    n = ENTRY_FRAME + math.ceil(travel / case.speed) + 5
    t = np.arange(n) / fps
    t0 = ENTRY_FRAME / fps
    x = front_position(np.maximum(t, t0), SETUP.drive, ETA, 1.0, SETUP.channel, SETUP.tubes, look.inlet_offset, t0)
    x = np.where(t >= t0, x, np.nan)
    x_px = (x - look.inlet_offset) * look.px_per_m
    truth = np.where((x_px >= 0) & (x_px <= look.width_px), x_px, np.nan)
    return list(render_frames(x, look)), truth, fps


def evaluate(case: Case, methods=METHODS, rec=None) -> list[dict]:
    """Track a case with every method and score it (one row per method); ``rec`` is the
    case's :func:`recording` when already rendered."""
    frames, truth, fps = rec or recording(case)
    setup = replace(SETUP, fps=fps, scale=case.look.px_per_m)
    rows = []
    for method in methods:
        result, reason = run_method(method, frames, case.look.direction)
        row = {"axis": case.axis, "value": str(case.value), "method": method.name, "speed_px_frame": case.speed,
               "fps_recording": fps, "frames": len(frames), "contrast": case.look.dry - case.look.liquid,
               "noise": case.look.noise, "flicker": case.look.flicker, "jitter_px": case.look.jitter_px,
               "drifting_dust": case.look.drifting_dust, "jpeg_quality": case.look.jpeg_quality}
        row.update(score(result, truth, case.look.width_px, setup, case.look.px_per_m, fps, ETA))
        row["note"] = reason or row["note"]
        rows.append(row)
    return rows


def edges(points: pd.DataFrame) -> pd.DataFrame:
    """Per method and axis: the last passing value before the first failure (``inside``),
    that failure (``outside``, empty when none), scanning from benign to harsh. The
    contrast grid gives one axis per noise level: contrast falling at that noise."""
    rows = []
    for method, pts in points.groupby("method", sort=False):
        lines = {axis: pts[pts["axis"] == axis] for axis in AXES}
        for noise in NOISES:
            sel = pts[(pts["axis"] == "contrast") & (pts["noise"] == noise)]
            lines[f"contrast@noise={noise:g}"] = sel.sort_values("contrast", ascending=False)
        for axis, line in lines.items():
            if line.empty:
                continue
            passed = line["passed"].to_numpy()
            values = (line["contrast"] if axis.startswith("contrast") else line["value"]).to_numpy()
            first_fail = int(np.argmin(passed)) if not passed.all() else len(passed)
            rows.append({"method": method, "axis": axis,
                         "inside": values[first_fail - 1] if first_fail > 0 else None,
                         "outside": values[first_fail] if first_fail < len(passed) else None,
                         "passes_beyond_edge": int(passed[first_fail:].sum())})
    return pd.DataFrame(rows)


def plot(points: pd.DataFrame, path: Path, title: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(points["method"]))
    axes_1d = [("speed", ("speed_slow", "speed_fast"), "speed_px_frame", "front speed [px/frame]", True),
               ("flicker", ("flicker",), "flicker", "flicker amplitude", False),
               ("jitter", ("jitter_px",), "jitter_px", "camera jitter [px rms]", False),
               ("dust", ("drifting_dust",), "drifting_dust", "drifting dust specks", False),
               ("jpeg", ("jpeg_quality",), "jpeg_quality", "JPEG quality", False)]
    fig, grid = plt.subplots(len(methods), 1 + len(axes_1d), figsize=(3.2 * (1 + len(axes_1d)), 2.6 * len(methods)),
                             squeeze=False)
    for i, method in enumerate(methods):
        pts = points[points["method"] == method]
        ax = grid[i, 0]
        cn = pts[pts["axis"] == "contrast"]
        cs, ns = sorted(cn["contrast"].unique()), sorted(cn["noise"].unique())
        img = np.full((len(ns), len(cs)), np.nan)
        for _, r in cn.iterrows():
            img[ns.index(r["noise"]), cs.index(r["contrast"])] = float(r["passed"])
            err = r["eta_err_pct"]
            ax.text(cs.index(r["contrast"]), ns.index(r["noise"]),
                    "lost" if r["lost"] else (f"{err:+.1f}" if np.isfinite(err) else "—"), ha="center",
                    va="center", fontsize=6)
        ax.imshow(img, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        ax.set_xticks(range(len(cs)), [f"{c:g}" for c in cs], fontsize=7)
        ax.set_yticks(range(len(ns)), [f"{n:g}" for n in ns], fontsize=7)
        ax.set_xlabel("contrast [grey levels]", fontsize=8)
        ax.set_ylabel(f"{method}\nnoise σ [grey levels]", fontsize=8)
        for j, (_, names, col, label, logx) in enumerate(axes_1d, start=1):
            ax = grid[i, j]
            sel = pts[pts["axis"].isin(names)].drop_duplicates(col)
            if sel.empty:
                ax.set_visible(False)
                continue
            x = sel[col].astype(float).to_numpy()
            y = np.clip(np.abs(sel["eta_err_pct"].to_numpy(dtype=float)), 1e-3, 1e3)
            y = np.where(np.isfinite(y), y, 1e3)
            ok, lost = sel["passed"].to_numpy(bool), sel["lost"].to_numpy(bool)
            ax.scatter(x[ok], y[ok], color="tab:green", s=22, label="pass")
            ax.scatter(x[~ok & ~lost], y[~ok & ~lost], color="tab:orange", s=22, label="|η error| > 2 % (top: no η)")
            ax.scatter(x[lost], y[lost], color="tab:red", marker="x", s=26, label="front lost")
            ax.axhline(2.0, color="grey", lw=0.8)
            ax.set_yscale("log")
            ax.set_ylim(5e-4, 2e3)
            if logx:
                ax.set_xscale("log")
            if col == "jpeg_quality":
                ax.invert_xaxis()
            ax.set_xlabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
            if j == 1:
                ax.set_ylabel("|η error| [%]", fontsize=8)
            if i == 0 and j == len(axes_1d):
                ax.legend(fontsize=6, loc="upper left")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two values per axis (CI smoke test)")
    ap.add_argument("--out", type=Path, default=Path("results/bench"))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    todo = cases(args.quick)
    unique = list({(c.look, c.speed): c for c in todo}.values())  # the baseline closes every axis: run it once
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        done = dict(zip(((c.look, c.speed) for c in unique), pool.map(evaluate, unique)))
    points = pd.DataFrame([{**r, "axis": c.axis, "value": str(c.value)} for c in todo for r in done[(c.look, c.speed)]])
    found = edges(points)
    points.to_csv(args.out / "tracking_failure_map.csv", index=False, float_format="%.6g")
    found.to_csv(args.out / "tracking_failure_edges.csv", index=False)
    plot(points, args.out / "tracking_failure_map.png",
         f"Pass (η within 2 %, front never lost) per tracker and condition; baseline {BASE.width_px}×{BASE.height_px} px "
         f"at {BASE.px_per_m * 1e-3:g} px/mm, contrast {BASE.dry - BASE.liquid:g}, σ = {BASE.noise:g}, "
         f"{BASE_SPEED:g} px/frame; {machine()}")
    with pd.option_context("display.width", 200, "display.max_rows", 200):
        print(found.to_string(index=False))
    print(f"written {args.out}/tracking_failure_map.csv, tracking_failure_edges.csv, tracking_failure_map.png")


if __name__ == "__main__":
    main()
