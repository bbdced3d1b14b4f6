"""Issue figures for recordings as filmed: each condition of frontrheo.synthetic_conditions
rendered at 800 × 600 px, analysed with the flags a user passes (η error, share of the
in-view frames tracked, RMS against the truth), and the real recording of
``tests/data/wettingfront_example.mp4`` against its own project's reference tracker.

    python pipelines/recording_conditions.py [--out results/bench] [--frames 110]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from frontrheo.analysis import analyze_video
from frontrheo.benchmarks.real_footage import REAL_FOOTAGE as REAL, row_jump_reference
from frontrheo.config import build_setup
from frontrheo.synthetic import Look
from frontrheo.synthetic_conditions import ETA_TRUE, conditions, in_view, render



def condition_row(name: str, look: Look, frames: int, folder: Path) -> dict:
    video = folder / f"{name.replace(' ', '_').replace(',', '').replace('°', 'deg').replace('%', 'pct')}.avi"
    truth, flags, drawn = render(name, video, look, frames=frames)
    started = time.perf_counter()
    try:
        a = analyze_video(video, build_setup(flags))
    except Exception as exc:  # a failed condition is a row of the table, not the end of the script
        return {"condition": name, "flags": _flags(flags), "eta_err_pct": np.nan, "tracked_pct": 0.0,
                "rms_mm": np.nan, "seconds": time.perf_counter() - started, "note": str(exc)[:120]}
    seconds = time.perf_counter() - started
    eta = a.rheology.fits["newtonian"].params["eta"]
    want = set(in_view(truth, drawn))
    got = set(a.rheology.trace.frame.tolist())
    ref = truth.set_index("frame").loc[a.rheology.trace.frame, "x_mm"].to_numpy()
    err = a.rheology.trace.x * 1e3 - ref
    return {"condition": name, "flags": _flags(flags), "eta_err_pct": 100 * (eta / ETA_TRUE - 1),
            "tracked_pct": 100 * len(want & got) / max(len(want), 1), "rms_mm": float(np.sqrt(np.nanmean(err[3:] ** 2))),
            "seconds": seconds, "note": "; ".join(n for n in a.rheology.notes if not n.startswith("trace ended"))[:120]}


def _flags(flags: dict) -> str:
    skip = {"height", "width", "pressure", "tube"}
    return " ".join(f"--{k.replace('_', '-')} {v}" for k, v in flags.items() if k not in skip) or "–"


def real_recording() -> dict:
    """The real footage as filmed, with --scale 20px/mm, against the row of the largest
    jump of the row-mean grey level (the footage's own project's tracker)."""
    ref = row_jump_reference(REAL)
    a = analyze_video(REAL, build_setup({"height": "300um", "scale": "20px/mm"}))
    frame = a.track.frame
    dev = a.track.x_px - ref[frame]
    return {"frames": len(ref), "tracked": len(frame), "first": int(frame[0]), "last": int(frame[-1]),
            "median_abs_dev_px": float(np.median(np.abs(dev))), "p95_abs_dev_px": float(np.percentile(np.abs(dev), 95))}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results/bench")
    p.add_argument("--frames", type=int, default=110)
    args = p.parse_args(argv)
    look = Look(width_px=800, height_px=600, px_per_m=120e3)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [condition_row(name, look, args.frames, Path(tmp)) for name in conditions(look.px_per_m)]
    table = pd.DataFrame(rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "recording_conditions.csv", index=False, float_format="%.4g")
    with pd.option_context("display.width", 200, "display.max_colwidth", 60):
        print(table[["condition", "flags", "eta_err_pct", "tracked_pct", "rms_mm", "seconds"]].to_string(
            index=False, float_format=lambda v: f"{v:.3f}"))
        for r in rows:
            if r["note"]:
                print(f"  {r['condition']}: {r['note']}")
    real = real_recording()
    print(f"real recording {REAL.name}: {real['tracked']} of {real['frames']} frames tracked "
          f"(frames {real['first']}–{real['last']}), median |x − reference| = {real['median_abs_dev_px']:.2f} px, "
          f"95th percentile {real['p95_abs_dev_px']:.2f} px")
    ok = (table["eta_err_pct"].abs() <= 1.0).all() and (table["tracked_pct"] >= 95).all()
    return 0 if ok and real["last"] == real["frames"] - 1 and real["median_abs_dev_px"] <= 3 else 1


if __name__ == "__main__":
    sys.exit(main())
