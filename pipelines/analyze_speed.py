"""`frontrheo analyze` end to end, as a user times it, against the OpenCV decode rate.

An 800 × 600 px MJPG recording of 2 031 frames (water, 150 µm, 400 Pa; rendered once, or
``--video``) is decoded by OpenCV (``cv2.VideoCapture.read``, the BGR frames a plain loop
gets), decoded to grey as frontrheo reads it, and analysed by the command in a fresh process
(start-up, survey, tracking, fits and every output), alternately, ``--repeat`` times; the best
of each is reported with the ratio analyze / decode. ``--before`` names a checkout of other
code (a git worktree of an earlier commit), whose command is timed in the same alternation.
``--phases`` then times the command's phases in one fresh process per checkout (:data:`PHASES`:
imports, survey and tracking with the tracker's stages per frame, fits, budget, outputs).

    python pipelines/analyze_speed.py [--video speed.avi] [--repeat 3] [--before /tmp/base] [--phases]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from frontrheo.config import build_setup
from frontrheo.synthetic import Look, filling_trace, synthesize
from frontrheo.video import open_frames

ROOT = Path(__file__).resolve().parents[1]
FRAMES = 2031
SIDECAR = 'height = "150um"\npressure = "400Pa"\ntube = ["5cm:125um"]\ninlet_offset = "0.5mm"\nscale = "200px/mm"\n'


#: run as ``python -c PHASES VIDEO OUT``: the phases of ``analyze`` as cmd_analyze runs them,
#: and the tracker's stages (wall time per frame, by timers around their methods), as JSON
PHASES = """
import collections, json, sys, time
started = time.perf_counter()
from frontrheo.analysis import analyze_video, summary
from frontrheo.config import resolve_setup
from frontrheo.output import write_results
from frontrheo import coarse_front, dry_channel, front_refinement, tracking
imported = time.perf_counter()
spent = collections.Counter()
def timed(cls, name, stage):
    method = getattr(cls, name)
    def run(*args, **kwargs):
        t = time.perf_counter()
        out = method(*args, **kwargs)
        spent[stage] += time.perf_counter() - t
        return out
    setattr(cls, name, run)
for cls, name, stage in ((tracking._Tracker, "step", "step"), (front_refinement.FrontRefinement, "tip", "edge"),
                         (dry_channel.DryChannel, "foreground", "MOG2"),
                         (dry_channel.DryChannel, "levelled", "levelling"),
                         (coarse_front.CoarseFront, "blob_lead", "blob")):
    timed(cls, name, stage)
a = analyze_video(sys.argv[1], resolve_setup(sys.argv[1], {}))
analysed = time.perf_counter()
summary(a)  # the uncertainty budget, kept on the analysis for the outputs
budgeted = time.perf_counter()
write_results(a, sys.argv[2])
tracking_s = a.track.frames_read / a.frames_per_s
print(json.dumps({"imports_s": imported - started, "survey_and_tracking_s": tracking_s,
                  "fits_s": analysed - imported - tracking_s, "budget_s": budgeted - analysed,
                  "outputs_s": time.perf_counter() - budgeted, "total_s": time.perf_counter() - started,
                  **{f"{k}_ms_per_frame": 1e3 * v / a.track.frames_read for k, v in spent.items()}}))
"""


def render(path: Path) -> None:
    look = Look(width_px=800, height_px=600, px_per_m=200e3, noise=4.0)
    setup = build_setup({"height": "150um", "pressure": "400Pa", "tube": ["5cm:125um"], "inlet_offset": "0.5mm"})
    t, x = filling_trace(setup, 1e-3, 1.0, 1000.0, FRAMES, 0.02)
    x = setup.edge_offset + (x - setup.edge_offset) * (0.8 * 4e-3 / np.nanmax(x))  # stays in view
    synthesize(path, t, x, look, 1000.0)
    path.with_suffix(".toml").write_text(SIDECAR)


def decode(path: Path) -> int:
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    return n


def decode_grey(path: Path) -> int:
    return sum(1 for _ in open_frames(path))


def analyze(path: Path, out: Path, code: Path) -> int:
    """``frontrheo analyze`` of ``path`` in a fresh process, frontrheo imported from ``code``
    (run there: ``python -m`` puts the working folder first on the import path)."""
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(code), os.environ.get("PYTHONPATH")])))
    subprocess.run([sys.executable, "-m", "frontrheo.cli", "analyze", str(path.resolve()), "-o", str(out.resolve()),
                    "--quiet"], check=True, env=env, cwd=code)
    return FRAMES


def phases(path: Path, out: Path, code: Path) -> dict[str, float]:
    """:data:`PHASES` of ``analyze`` on ``path`` in a fresh process, frontrheo from ``code``."""
    shutil.rmtree(out, ignore_errors=True)
    run = subprocess.run([sys.executable, "-c", PHASES, str(path.resolve()), str(out.resolve())], check=True,
                         cwd=code, env=dict(os.environ, PYTHONPATH=str(code)), capture_output=True, text=True)
    return json.loads(run.stdout.splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--video", type=Path, help="an existing rendering (with its sidecar) instead of a new one")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--before", type=Path, help="a checkout of other code to time beside this one")
    p.add_argument("--phases", action="store_true", help="then time the command's phases in each checkout")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        video = args.video or Path(tmp) / "speed.avi"
        if args.video is None:
            print(f"rendering {FRAMES} frames (about two minutes) ...", flush=True)
            render(video)
        jobs = {"decode (BGR)": lambda: decode(video), "decode (grey)": lambda: decode_grey(video),
                "analyze end to end": lambda: analyze(video, Path(tmp) / "out", ROOT)}
        if args.before is not None:
            jobs["analyze, before"] = lambda: analyze(video, Path(tmp) / "out_before", args.before.resolve())
        best: dict[str, float] = {}
        for _ in range(args.repeat):
            for name, job in jobs.items():
                started = time.perf_counter()
                n = job()
                rate = n / (time.perf_counter() - started)
                best[name] = max(best.get(name, 0.0), rate)
                print(f"{name}: {rate:.0f} frames/s", end="; ", flush=True)
            print("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()), flush=True)
        if args.phases:
            codes = {"now": ROOT, **({"before": args.before.resolve()} if args.before is not None else {})}
            split = {name: phases(video, Path(tmp) / f"phases_{name}", code) for name, code in codes.items()}
            for key in split["now"]:
                print(f"{key:>28}: " + "   ".join(f"{name} {v.get(key, np.nan):6.3f}" for name, v in split.items()))
    for name, rate in best.items():
        print(f"{name:>20}: {rate:7.1f} frames/s  ({rate / best['decode (BGR)']:.2f}× decode (BGR))")
    print(f"analyze / decode (BGR): {best['analyze end to end'] / best['decode (BGR)']:.2f}  "
          f"(/ decode (grey): {best['analyze end to end'] / best['decode (grey)']:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
