"""Command line: ``sph run CASE.toml -o run.h5 [--arch cpu|gpu] [--quiet] [--debug]`` and
``sph render run.h5 -o run.avi [--fps F] [--scale S] [--size WxH] [--inlet-offset L]``
(sph.render).

The rules are frontrheo's (frontrheo.cli). Every error a user can cause (a missing or invalid
case file, a bad flag, an output that must not be replaced, a case too large for the machine)
is one line ``error: ...`` on stderr with exit status 2, checked before anything is written;
a solver stop (a wall leak, a blow-up) is one line with exit status 1; Ctrl-C (or SIGTERM)
is exit status 130, and an output being written is removed. Anything else is a bug:
``error: unexpected ...``, exit status 3, and ``--debug`` shows its traceback. ``sph render``
imports no Taichi.
"""
import argparse
import logging
import os
import re
import signal
import sys
from contextlib import contextmanager

from frontrheo.usage_parser import OneLineParser

from . import __version__
from .errors import CaseError, InputError, SolverError, SolverStop, SphError
from .runtime import TimeProgress, init_taichi

log = logging.getLogger("sph")


def _parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="sph", description="Taichi weakly-compressible SPH solver")
    parser.add_argument("--version", action="version", version=f"sph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    run = sub.add_parser("run", help="run a case file, write an HDF5 run file")
    run.add_argument("case", help="case file (TOML)")
    run.add_argument("-o", "--output", required=True, help="output HDF5 file (.h5)")
    run.add_argument("--arch", choices=("cpu", "gpu"), default="cpu")
    run.add_argument("--quiet", action="store_true", help="no progress bar, warnings only")
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    run.set_defaults(func=run_case)
    render = sub.add_parser("render", help="render a channel run as a microscope video (an SPH run: from its particles)")
    render.add_argument("run", help="run file (HDF5) with a front trace")
    render.add_argument("-o", "--output", required=True,
                        help="output video (.avi, .mp4 or .tif), with its sidecar VIDEO-stem.toml beside it")
    render.add_argument("--fps", default=None, help="frame rate, e.g. 500 or 500fps (default: the run's "
                        "[output] frame_rate; 500 for a lumped run)")
    render.add_argument("--scale", default="200px/mm", help="image scale, e.g. 200px/mm (default)")
    render.add_argument("--size", default="800x600", help="frame WIDTHxHEIGHT in px (default 800x600)")
    render.add_argument("--inlet-offset", default="0mm",
                        help="distance from the channel inlet to the frame's inlet-side edge (default 0mm)")
    render.add_argument("--quiet", action="store_true")
    render.add_argument("--debug", action="store_true", help="show tracebacks")
    render.set_defaults(func=render_video)
    return parser


@contextmanager
def _solver_stops():
    """A solver stop (:class:`~sph.errors.SolverError`) as :class:`~sph.errors.SolverStop`."""
    try:
        yield
    except SolverError as exc:
        raise SolverStop(str(exc)) from None


def run_case(args) -> int:
    from .case import load_case
    from .output import check_output
    from .resources import check_resources, check_steps

    check_output(args.output, args.case)
    case = load_case(args.case)
    if case.scene == "channel":  # lumped | sph2d | sph3d (sph.channel.simulation)
        from .channel.scene import Channel
        from .channel.simulation import run_channel, run_end

        if case.model != "lumped":
            check_resources(case, args.case, args.output, args.arch)
            scene = Channel.of_case(case)
            check_steps(args.case, run_end(case, scene), case.solver.cfl, case.solver.h_ratio * case.spacing,
                        scene.sound_speed())
        with _solver_stops():
            summary = run_channel(case, args.output, arch=args.arch, quiet=args.quiet)
        log.info("wrote %s (%s, %d steps, %.1f s)", args.output, summary["model"], summary["steps"],
                 summary["wall_time_s"])
        return 0
    check_resources(case, args.case, args.output, args.arch)
    init_taichi(args.arch, case.solver.precision, quiet=args.quiet)
    from .output import RunWriter
    from .simulation import Simulation

    try:
        sim = Simulation(case)
    except ValueError as exc:  # a scene or the solver refusing the case's values
        raise CaseError(f"{args.case}: {exc}") from None
    c0 = sim.parameters["sound_speed_m_per_s"]
    if not c0 > 0:  # a scene whose reference velocity is not positive (no body force, no tension)
        raise CaseError(f"{args.case}: the sound speed c0 resolved from the case is {c0:g} m/s: nothing "
                        "drives a flow; give [fluid] sound_speed")
    check_steps(args.case, case.end_time, case.solver.cfl, sim.parameters["smoothing_length_m"], c0)
    with (TimeProgress(case.end_time, quiet=args.quiet) as progress, _solver_stops(),
          RunWriter(args.output, sim.parameters, case.text, sim.particles) as w):
        sim.run(w, progress)
    log.info("wrote %s (%d steps)", args.output, sim.solver.steps)
    return 0


def render_video(args) -> int:
    from frontrheo.errors import FrontrheoError
    from frontrheo.units import parse_quantity

    from .render import render_run

    values = []
    for flag, text, kind in (("--fps", args.fps, "frame_rate"), ("--scale", args.scale, "scale"),
                             ("--inlet-offset", args.inlet_offset, "length")):
        try:
            values.append(None if text is None else parse_quantity(text, kind))
        except FrontrheoError as exc:
            raise InputError(f"{flag} {text!r}: {exc}") from None
    fps, scale, offset = values
    size = re.fullmatch(r"\s*(\d{1,6})\s*[xX×]\s*(\d{1,6})\s*", args.size)
    if size is None:
        raise InputError(f"--size {args.size!r} must be WIDTHxHEIGHT in px, e.g. 800x600")
    r = render_run(args.run, args.output, px_per_m=scale, fps=fps, size=(int(size[1]), int(size[2])),
                   inlet_offset=offset)
    log.info("wrote %s and its sidecar (%g fps, %g px/mm)", r.path, r.fps, r.px_per_m * 1e-3)
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "false")  # stdout stays empty; init_taichi logs it
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO,
                        format="%(message)s", stream=sys.stderr)
    from frontrheo.errors import FrontrheoError

    try:  # SIGTERM as Ctrl-C: the outputs being written are removed
        terminate = signal.signal(signal.SIGTERM, _interrupt)
    except ValueError:  # not the main thread: signals stay as they are
        terminate = None
    try:
        return args.func(args)
    except (SphError, FrontrheoError) as exc:
        if args.debug:
            raise
        return _error(str(exc), getattr(exc, "status", 2))
    except KeyboardInterrupt:
        return _error("interrupted", 130)
    except OSError as exc:  # the file system refusing (a full disk, a permission)
        if args.debug or exc.errno is None:
            raise
        return _error(f"{exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else ""), 2)
    except Exception as exc:  # a bug, not bad input: still one line unless --debug
        if args.debug:
            raise
        return _error(f"unexpected {type(exc).__name__}: {exc} (rerun with --debug for the traceback)", 3)
    finally:
        if terminate is not None:
            signal.signal(signal.SIGTERM, terminate)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _error(message: str, status: int) -> int:
    print("error: " + " ".join(message.split()), file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
