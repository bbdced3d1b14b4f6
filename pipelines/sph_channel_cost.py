"""Where a channel case's step spends its time: each loop of the one-launch step (sph.solver) in
a kernel of its own (sph.step_loops), timed with a sync, and the neighbour rebuild's parts
(sph.neighbours.CellGrid.rebuild_parts).

    python pipelines/sph_channel_cost.py [CASE.toml] [--steps 300] [--threads N]

CASE defaults to the shipped water case. The case is stepped 30 steps first; then each loop runs
``steps`` times on that state (their minimum and median in µs), the step as `sph run` takes it
is timed over ``steps`` steps, and the rebuild's parts (count, placement, reorder, list build,
positions) 20 times. The loops alone add up to less than a step: a step also pays its launch,
the pool's wake-up and, on some steps, the rebuild (the share printed). ``--threads 1`` times one
core, which another job on a shared machine disturbs less.
"""
import argparse
import collections
import math
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", nargs="?", default=str(ROOT / "sph" / "cases" / "channel" / "water_300um.toml"))
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=0, help="Taichi's CPU threads (0: sph's default)")
    args = ap.parse_args(argv)
    import taichi as ti

    if args.threads:
        ti.init(arch=ti.cpu, default_fp=ti.f64, cpu_max_num_threads=args.threads, log_level=ti.WARN)
    else:
        from sph.runtime import init_taichi

        init_taichi("cpu", "f64")
    from sph.case import load_case
    from sph.channel.simulation import ChannelSimulation
    from sph.step_loops import loop_kernels

    sim = ChannelSimulation(load_case(args.case))
    s = sim.solver
    s.initialise()
    for _ in range(30):
        s.advance(math.inf)

    loops = loop_kernels(s)
    for _, fn in loops:  # compile
        fn()
    times = collections.defaultdict(list)
    for _ in range(args.steps):
        for name, fn in loops:
            ti.sync()
            t0 = time.perf_counter()
            fn()
            ti.sync()
            times[name].append(time.perf_counter() - t0)
    n0, b0, t0 = s.steps, s.grid.builds, time.perf_counter()
    while s.steps < n0 + args.steps:
        s.advance(math.inf)
    ti.sync()
    step = (time.perf_counter() - t0) / (s.steps - n0)
    rebuilt = (s.grid.builds - b0) / (s.steps - n0)
    g = s.grid
    parts = collections.defaultdict(list)
    for _ in range(20):
        for name, fn in g.rebuild_parts():
            ti.sync()
            t1 = time.perf_counter()
            fn()
            ti.sync()
            parts[name].append(time.perf_counter() - t1)
    rebuild = sum(min(v) for v in parts.values())
    kind, listed = s.f.kind.to_numpy(), g.n_neighbours.to_numpy()
    print(f"{args.case}: {s.n_fluid} fluid + {s.f.n - s.n_fluid} wall particles, {listed[kind == 0].mean():.1f} "
          f"neighbours listed per fluid particle, {listed[kind != 0].mean():.1f} per wall particle "
          f"({np.count_nonzero(listed[kind != 0])} walls with any)")
    total = 0.0
    for name, v in times.items():
        total += min(v)
        print(f"  {name:12s} min {min(v) * 1e6:8.1f} µs   median {np.median(v) * 1e6:8.1f} µs")
    print(f"  loops        {total * 1e6:8.1f} µs (sum of minima)")
    print(f"  rebuild      {rebuild * 1e6:8.1f} µs on {100 * rebuilt:.0f} % of the steps: "
          + ", ".join(f"{k} {min(v) * 1e6:.0f}" for k, v in parts.items()))
    print(f"  step as `sph run` takes it: {step * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
