"""Wall time of ``frontrheo batch`` on 12 synthetic replicate recordings, serial vs parallel.

Two conditions (water, 150 µm channel, 300 and 500 Pa) with six replicates each, 800×300 px
at 120 px/mm like the bundled samples (frontrheo.synthetic_batch). Each configuration runs
the command line in a fresh output folder, so the times include start-up (and, in parallel,
the local Dask cluster's), as a user sees them; "work" is the sum of the per-recording
times in batch.csv (analysis and writing its results), the rest is start-up and overhead.

    python pipelines/batch_timing.py [--repeat 2] [--frames-factor 1] [--work /tmp/batch_timing]

``--frames-factor k`` records every condition at k times the frame rate (k times the
frames per recording), for longer recordings; keep 400 fps × k ≤ 1000 (above that the
synthetic AVI writer switches muxer and the files do not decode cleanly here).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from frontrheo.synthetic import Look
from frontrheo.synthetic_batch import CONDITIONS, write_replicates

LOOK = Look(width_px=800, height_px=300, px_per_m=120e3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="runs per configuration (the best is reported)")
    ap.add_argument("--frames-factor", type=int, default=1, help="frame rate and frame count multiplier")
    ap.add_argument("--work", type=Path, default=Path("/tmp/batch_timing"))
    args = ap.parse_args()
    k = args.frames_factor
    videos = args.work / f"videos-x{k}"
    if not videos.is_dir():
        conditions = {name: dict(keys, fps=keys["fps"] * k) for name, keys in CONDITIONS.items()}
        write_replicates(videos, replicates=6, look=LOOK, frames=110 * k, conditions=conditions)
    n = len(list(videos.glob("*.avi")))
    exe = Path(sys.executable).with_name("frontrheo")
    configs = {"serial (--jobs 1)": ["--jobs", "1"], f"parallel ({os.cpu_count()} workers, default)": []}
    print(f"{n} recordings of {110 * k} frames, {os.cpu_count()} cores, "
          f"load average before: {os.getloadavg()[0]:.2f}")
    times: dict[str, list[float]] = {name: [] for name in configs}
    work: dict[str, list[float]] = {name: [] for name in configs}
    for _ in range(args.repeat):  # interleaved, so that a change of load hits both alike
        for name, extra in configs.items():
            out = args.work / "out"
            shutil.rmtree(out, ignore_errors=True)
            started = time.perf_counter()
            subprocess.run([str(exe), "batch", str(videos), "-o", str(out), "--quiet", *extra], check=True)
            times[name].append(time.perf_counter() - started)
            work[name].append(float(pd.read_csv(out / "batch.csv")["seconds"].sum()))
    for name in configs:
        best = times[name].index(min(times[name]))
        print(f"  {name:<32} best {times[name][best]:6.2f} s wall, work {work[name][best]:5.2f} s  "
              f"(all: {', '.join(f'{t:.2f}' for t in times[name])})")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
