"""Accuracy and speed of `frontrheo analyze` on synthetic recordings of known truth.

Accuracy: 800×600 px MJPG videos at 200 px/mm (the thesis camera), sensor noise σ = 4
grey levels, lamp vignetting and dust, of water in 150 and 300 µm channels at 300–500 Pa
and of a shear-thinning fluid (n = 0.6) at 300–700 Pa. For each: front RMS error and bias
[px] against the rendered leading edge, and the recovered η, or K and n, with the scale
given and with the scale calibrated from the channel walls.

Speed: on one 800×600 MJPG video, the raw decode rate, decode with plain full-frame MOG2
(the thesis' method), and `analyze` end to end, in the same run.

    python pipelines/analyze_benchmark.py [--quick] [--out results/bench]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from frontrheo.analysis import analyze_video
from frontrheo.benchmarks.filling_cases import LOOK, cases, render_case
from frontrheo.config import build_setup
from frontrheo.output import write_results
from frontrheo.synthetic import filling_trace, synthesize
from frontrheo.video import open_frames


def accuracy(workdir: Path, quick: bool) -> pd.DataFrame:
    rows = []
    look = LOOK.with_(width_px=400, height_px=300, px_per_m=100e3) if quick else LOOK
    for k, (name, keys, fluid) in enumerate(cases(quick)):
        setup, truth = render_case(workdir / f"{name}.avi", keys, fluid, look.with_(seed=k))
        for scale_mode in ("given", "walls"):
            s = replace(setup, scale=look.px_per_m if scale_mode == "given" else None)
            a = analyze_video(workdir / f"{name}.avi", s)
            rh = a.rheology
            g = truth.set_index("frame").loc[a.track.frame, "x_px"].to_numpy()
            err = a.track.x_px - g
            row = {"case": name, "scale": scale_mode, "frames": len(truth), "fps": setup.fps,
                   "tracked": len(err), "rms_px": float(np.sqrt(np.mean(err**2))), "bias_px": float(np.mean(err)),
                   "px_per_mm": a.px_per_m * 1e-3, "fluid_found": rh.fluid, "segments": len(rh.segments)}
            K, n = fluid
            if n == 1.0:
                eta = rh.fits["newtonian"].params["eta"]
                row.update(eta_mPa_s=eta * 1e3, eta_err_pct=100 * (eta / K - 1),
                           eta_stderr_mPa_s=rh.fits["newtonian"].stderr["eta"] * 1e3)
            else:
                pf = rh.fits["power_law"].params
                row.update(n_fit=pf["n"], n_err=pf["n"] - n, K_fit=pf["K"], K_err_pct=100 * (pf["K"] / K - 1))
                if "flow_curve" in rh.fits:
                    fc = rh.fits["flow_curve"].params
                    row.update(n_flow_curve=fc["n"], K_flow_curve_err_pct=100 * (fc["K"] / K - 1))
            rows.append(row)
            print(_line(row), flush=True)
    return pd.DataFrame(rows)


def _line(row: dict) -> str:
    head = f"{row['case']:>18} scale={row['scale']:<5} rms={row['rms_px']:.3f}px bias={row['bias_px']:+.3f}px"
    if "eta_err_pct" in row:
        return head + f"  η={row['eta_mPa_s']:.4f} mPa·s ({row['eta_err_pct']:+.2f} %)"
    return head + f"  n={row['n_fit']:.4f} ({row['n_err']:+.4f})  K {row['K_err_pct']:+.2f} %"


def _rate(job) -> float:
    t0 = time.perf_counter()
    n = job()
    return n / (time.perf_counter() - t0)


def speed(workdir: Path, quick: bool) -> pd.DataFrame:
    """Decode, plain MOG2 and analyze rates [frames/s] on one 800×600 MJPG video, same run,
    each the best of three repeats (one when quick)."""
    frames, repeats = (120, 1) if quick else (600, 3)
    setup = build_setup({"height": "150um", "pressure": "400Pa", "tube": ["5cm:125um"], "inlet_offset": "0.5mm"})
    fps = 1000.0
    t, x = filling_trace(setup, 1e-3, 1.0, fps, frames, 0.02)
    x = setup.edge_offset + (x - setup.edge_offset) * (0.8 * 4e-3 / np.nanmax(x))  # stays in view
    path = workdir / "speed.avi"
    synthesize(path, t, x, LOOK, fps)
    s = replace(setup, fps=fps, scale=LOOK.px_per_m)

    def decode():
        cap = cv2.VideoCapture(str(path))
        n = 0
        while cap.read()[0]:
            n += 1
        return n

    def decode_gray():
        return sum(1 for _ in open_frames(path))

    def plain_mog2():
        mog = cv2.createBackgroundSubtractorMOG2(detectShadows=False)
        n = 0
        for f in open_frames(path):
            cv2.findContours(mog.apply(f), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            n += 1
        return n

    def analyze():
        return analyze_video(path, s).track.frames_read

    def analyze_and_write():
        a = analyze_video(path, s)
        write_results(a, workdir / "speed_results")
        return a.track.frames_read

    rates = {}
    for name, job in [("decode_fps", decode), ("decode_gray_fps", decode_gray), ("plain_mog2_fps", plain_mog2),
                      ("analyze_fps", analyze), ("analyze_and_write_fps", analyze_and_write)]:
        rates[name] = max(_rate(job) for _ in range(repeats))  # best of `repeats`: least disturbed
    a = analyze_video(path, s)
    rates["tracking_loop_fps"] = a.frames_per_s
    rates["frames"] = a.track.frames_read
    rates["analyze_over_decode"] = rates["analyze_fps"] / rates["decode_gray_fps"]
    for k, v in rates.items():
        print(f"{k:>24}: {v:.2f}" if isinstance(v, float) else f"{k:>24}: {v}")
    return pd.DataFrame([rates])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two small cases and a short speed run (CI smoke test)")
    ap.add_argument("--only", choices=["accuracy", "speed"], help="run one half")
    ap.add_argument("--out", type=Path, default=Path("results/bench"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, job in (("accuracy", accuracy), ("speed", speed)):
            if args.only in (None, name):
                job(Path(tmp), args.quick).to_csv(args.out / f"analyze_{name}.csv", index=False, float_format="%.6g")
                print(f"written {args.out}/analyze_{name}.csv")


if __name__ == "__main__":
    main()
