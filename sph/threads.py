"""Pin Taichi's CPU thread-pool workers one per core (Linux).

Taichi's CPU backend runs each parallel loop on a pool of worker threads that sleep between
loops; the master thread wakes them and waits. Linux tends to wake both sleepers onto the
waker's core (wake-affine placement), and while the master has not yet blocked the second
worker waits for a core instead of taking its share. On the 2-core CI machine one call of
the force loop over 10 000 particles then takes either 0.7 ms (both workers ran) or 1.3 ms
(one did all of it, the single-thread time), about half the calls each; median 1.04 ms.
With each worker pinned to its own core: median 0.73 ms, and the 2D step of the benchmark
drop (10 K particles, h = 1.3 ds) went 184 → 163 ns per particle. A pure arithmetic loop
scales 2.0× either way: the loss is placement, not the loop.

The workers are told apart from Taichi's other threads (the compiler's) by running a short
parallel loop a few times (~50 ms) and seeing which threads' CPU time grew
(``/proc/self/task/*/schedstat``, ns). OpenMP's OMP_PROC_BIND does the same for its own
pool. Where /proc or ``os.sched_setaffinity`` is missing, or the process may use one core
only, nothing happens.
"""
from __future__ import annotations

import os
import threading

_TASKS = "/proc/self/task"
_CALLS = 5


def thread_ids() -> set[int]:
    """Native ids of the process' threads (empty where /proc is missing)."""
    try:
        return {int(t) for t in os.listdir(_TASKS)}
    except OSError:
        return set()


def _cpu_ns(tid: int) -> int:
    try:
        with open(f"{_TASKS}/{tid}/schedstat") as fh:
            return int(fh.read().split()[0])
    except (OSError, ValueError, IndexError):
        return 0


def _busy_loop(threads: int):
    """A compiled parallel loop of ~10 ms of CPU, and the call that runs it."""
    import taichi as ti

    out = ti.field(float, 64 * threads)

    @ti.kernel
    def spin():
        for i in out:
            s = 0.0
            for k in range(20_000):
                s += ti.sin(s + k * 1e-3)
            out[i] = s

    def run():
        spin()
        ti.sync()
    run()  # compiles it (the compiler's threads are busy now, not later)
    return run


def pin_pool_workers(before: set[int]) -> list[int]:
    """Pin the pool workers among the threads that did not exist in ``before`` (taken just
    before ``ti.init``), one per allowed core; return the pinned thread ids."""
    if not hasattr(os, "sched_setaffinity"):
        return []
    cores = sorted(os.sched_getaffinity(0))
    main = threading.get_native_id()
    new = sorted(thread_ids() - before - {main})
    if len(cores) < 2 or not new:
        return []
    run = _busy_loop(len(cores))
    start = {t: _cpu_ns(t) for t in new}
    for _ in range(_CALLS):  # several calls: a worker that woke late in one shows in others
        run()
    workers = [t for t in new if _cpu_ns(t) - start[t] > 500_000]  # > 0.5 ms of CPU
    for k, tid in enumerate(workers):
        try:
            os.sched_setaffinity(tid, {cores[k % len(cores)]})
        except OSError:
            return workers[:k]
    return workers
