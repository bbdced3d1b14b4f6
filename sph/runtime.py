"""What a run needs of the machine it runs on: Taichi initialised for the chosen device
(:func:`init_taichi`, the one place entry points do it) and a progress bar over simulated
time (:class:`TimeProgress`, frontrheo's bar counting seconds instead of items)."""
from __future__ import annotations

import io
import logging
import time
from contextlib import redirect_stdout

from frontrheo.progress import Progress

from .errors import DeviceError

log = logging.getLogger("sph")

#: the bar's layout: simulated seconds done of the total, then the step and Δt
TIME_FORMAT = "{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]"


def _cuda_present() -> bool:
    import ctypes

    for name in ("libcuda.so.1", "libcuda.so", "nvcuda.dll"):
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def init_taichi(arch: str, precision: str, quiet: bool = True) -> None:
    """Initialise Taichi on ``arch`` (``cpu`` or ``gpu``) at ``precision`` (``f32`` or
    ``f64``). ``gpu`` means CUDA and must find it (probing other GPU backends on a machine
    without one can crash the process). On the CPU the thread pool's workers are pinned one
    per core (sph.threads)."""
    if arch == "gpu" and not _cuda_present():
        raise DeviceError("--arch gpu: no CUDA driver (libcuda) on this machine; use --arch cpu")
    import taichi as ti

    from .threads import pin_pool_workers, thread_ids

    before = thread_ids()
    # on CUDA, Taichi preallocates 1 GB for the fields unless told more: a million particles'
    # neighbour lists alone take 0.8 GB (3D, h = 1.3 ds) to 2.1 GB (1.8 ds)
    memory = {} if arch == "cpu" else {"device_memory_fraction": 0.8}
    with redirect_stdout(io.StringIO()):  # its "[Taichi] Starting on arch=..." print: logged instead
        ti.init(arch=ti.cpu if arch == "cpu" else ti.cuda,
                default_fp=ti.f64 if precision == "f64" else ti.f32,
                log_level=ti.WARN if quiet else ti.INFO, **memory)
    log.info("Taichi %s on %s, %s", ".".join(map(str, ti.__version__)), ti.lang.impl.current_cfg().arch.name, precision)
    if arch == "gpu" and ti.lang.impl.current_cfg().arch != ti.cuda:
        raise DeviceError("--arch gpu: Taichi could not start CUDA on this machine")
    if arch == "cpu":
        pin_pool_workers(before)


class TimeProgress(Progress):
    """frontrheo's progress bar over a run's simulated time [s], with the step and Δt;
    called as ``progress(t, dt, steps)`` after each launch (sph.simulation.TimeLoop.run) and
    redrawn at most every ``every`` seconds of wall time, so that short launches cost no
    terminal output."""

    def __init__(self, end_time: float, quiet: bool = False, every: float = 0.2):
        super().__init__("s", quiet=quiet, total=end_time)
        if self.bar is not None:
            self.bar.bar_format = TIME_FORMAT
        self.interval = every
        self.last = 0.0

    def __call__(self, t: float, dt: float, steps: int) -> None:
        now = time.monotonic()
        if self.bar is None or now - self.last < self.interval:
            return
        self.bar.set_postfix_str(f"step {steps}, dt {dt:.3g} s", refresh=False)
        self.bar.n = t
        self.bar.refresh()
        self.last = now
