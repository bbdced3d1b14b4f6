"""Command line: ``sph run CASE.toml -o run.h5 [--arch cpu|gpu] [--quiet]`` and
``sph render run.h5 -o run.avi`` (sph.render).

Bad input (missing or invalid case file, unknown key, bad value) and solver stops (a wall
leak, a blow-up) print one ``error: ...`` line on stderr and exit non-zero, without a
traceback and without an output file.
"""
import argparse
import logging
import sys
import time

log = logging.getLogger("sph")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sph", description="Taichi weakly-compressible SPH solver")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a case file, write an HDF5 run file")
    run.add_argument("case", help="case file (TOML)")
    run.add_argument("-o", "--output", required=True, help="output HDF5 file")
    run.add_argument("--arch", choices=("cpu", "gpu"), default="cpu")
    run.add_argument("--quiet", action="store_true", help="no progress bar, warnings only")
    render = sub.add_parser("render", help="render a channel run's front trace as a microscope video")
    render.add_argument("run", help="run file (HDF5) with a front trace")
    render.add_argument("-o", "--output", required=True, help="output video (.avi)")
    render.add_argument("--fps", default="500", help="frame rate, e.g. 500 or 500fps (default 500)")
    render.add_argument("--scale", default="200px/mm", help="image scale, e.g. 200px/mm (default)")
    render.add_argument("--size", default="800x600", help="frame WIDTHxHEIGHT in px (default 800x600)")
    render.add_argument("--inlet-offset", default="0mm",
                        help="distance from the channel inlet to the frame's inlet-side edge (default 0mm)")
    render.add_argument("--quiet", action="store_true")
    return parser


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
    """The one place entry points initialise Taichi. ``gpu`` means CUDA and must find it
    (probing other GPU backends on a machine without one can crash the process). On the CPU
    the thread pool's workers are pinned one per core (sph.threads)."""
    if arch == "gpu" and not _cuda_present():
        raise RuntimeError("--arch gpu: no CUDA driver (libcuda) on this machine; use --arch cpu")
    import taichi as ti

    from .threads import pin_pool_workers, thread_ids

    before = thread_ids()
    # on CUDA, Taichi preallocates 1 GB for the fields unless told more: a million particles'
    # neighbour lists alone take 0.8 GB (3D, h = 1.3 ds) to 2.1 GB (1.8 ds)
    memory = {} if arch == "cpu" else {"device_memory_fraction": 0.8}
    ti.init(arch=ti.cpu if arch == "cpu" else ti.cuda,
            default_fp=ti.f64 if precision == "f64" else ti.f32,
            log_level=ti.WARN if quiet else ti.INFO, **memory)
    if arch == "gpu" and ti.lang.impl.current_cfg().arch != ti.cuda:
        raise RuntimeError("--arch gpu: Taichi could not start CUDA on this machine")
    if arch == "cpu":
        pin_pool_workers(before)


class _Progress:
    """tqdm bar over simulated time with step, t, Δt and the ETA."""

    def __init__(self, end_time: float, every: float = 0.2):
        from tqdm import tqdm

        self.bar = tqdm(total=end_time, unit="s", unit_scale=False, dynamic_ncols=True,
                        bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]")
        self.every = every
        self.last = 0.0
        self.shown = 0.0

    def __call__(self, t: float, dt: float, steps: int) -> None:
        now = time.monotonic()
        if now - self.last >= self.every:
            self.bar.set_postfix_str(f"step {steps}, dt {dt:.3g} s", refresh=False)
            self.bar.update(t - self.shown)
            self.shown = t
            self.last = now

    def close(self) -> None:
        self.bar.update(self.bar.total - self.shown)
        self.bar.close()


def run(args) -> int:
    from .case import load_case

    case = load_case(args.case)
    if case.scene == "channel":  # lumped | sph2d | sph3d (sph.models)
        from .models import run_channel

        summary = run_channel(case, args.output, arch=args.arch, quiet=args.quiet)
        log.info("wrote %s (%s, %d steps, %.1f s)", args.output, summary["model"], summary["steps"],
                 summary["wall_time_s"])
        return 0
    init_taichi(args.arch, case.solver.precision, quiet=args.quiet)
    from .output import RunWriter
    from .simulation import Simulation

    sim = Simulation(case)
    particles = sim.scene.particles()
    progress = None if args.quiet else _Progress(case.end_time)
    try:
        with RunWriter(args.output, sim.parameters, case.text, particles) as w:
            sim.run(w, progress)
    finally:
        if progress is not None:
            progress.close()
    log.info("wrote %s (%d steps)", args.output, sim.solver.steps)
    return 0


def render(args) -> int:
    from .render import render_run

    from frontrheo.errors import FrontrheoError
    from frontrheo.units import parse_quantity

    try:
        fps = parse_quantity(args.fps, "frame_rate")
        scale = parse_quantity(args.scale, "scale")
        offset = parse_quantity(args.inlet_offset, "length")
    except FrontrheoError as exc:
        raise ValueError(str(exc)) from None
    try:
        size = tuple(int(v) for v in args.size.lower().split("x"))
        if len(size) != 2 or min(size) < 16:
            raise ValueError
    except ValueError:
        raise ValueError(f"--size {args.size!r} must be WIDTHxHEIGHT in px, e.g. 800x600") from None
    r = render_run(args.run, args.output, px_per_m=scale, fps=fps, size=size, inlet_offset=offset)
    log.info("wrote %s (%g fps, %g px/mm)", r.path, r.fps, r.px_per_m * 1e-3)
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO,
                        format="%(message)s", stream=sys.stderr)
    from .case import CaseError
    from .solver import SolverError

    try:
        return run(args) if args.command == "run" else render(args)
    except (CaseError, SolverError, RuntimeError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, CaseError) else 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
