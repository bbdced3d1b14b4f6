"""Command line: ``frontrheo analyze VIDEO --height 300um ...``.

Errors the user can cause print one line, ``error: ...``, and exit with status 2;
``--debug`` shows the traceback instead.
"""
from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from . import __version__
from .errors import FrontrheoError
from .usage_parser import OneLineParser

log = logging.getLogger("frontrheo")


def add_setup_flags(p: argparse.ArgumentParser) -> None:
    """The setup flags shared by ``analyze`` and ``batch`` (see :mod:`frontrheo.config`)."""
    g = p.add_argument_group("setup (quantities with units; a sidecar VIDEO-stem.toml may hold the same keys)")
    g.add_argument("--height", help="channel height b, e.g. 300um (required here or in the sidecar)")
    g.add_argument("--width", help="channel width w (default 1mm)")
    g.add_argument("--pressure", help="inlet gauge pressure ΔP, e.g. 500Pa")
    g.add_argument("--tube", action="append", default=[], metavar="LENGTH:RADIUS",
                   help="inlet tube segment, e.g. 5cm:125um (repeat for several)")
    g.add_argument("--surface-tension", help="surface tension γ for the capillary pressure, e.g. 72mN/m")
    g.add_argument("--contact-angle", help="contact angle θ, e.g. 30deg")
    g.add_argument("--fps", help="frame rate, overriding the container's (e.g. 500)")
    g.add_argument("--scale", help="image scale, e.g. 120px/mm (default: from the channel walls and --width)")
    g.add_argument("--inlet-offset", help="distance from the channel inlet to the frame's inlet-side edge "
                                          "(negative: the inlet lies that far inside the frame)")
    g.add_argument("--inlet-at", metavar="PX", help="pixel (column, or row for a vertical channel) where the channel "
                                                    "begins (default: the frame's edge, or where the walls begin)")
    g.add_argument("--direction", choices=["auto", "left-to-right", "right-to-left", "up", "down"],
                   help="the way the liquid moves in the frame (default: detect)")
    g.add_argument("--roi", metavar="X,Y,W,H", help="part of the frame to analyse, px (default: all of it)")
    g.add_argument("--liquid", choices=["darker", "brighter"],
                   help="how the liquid looks against the dry channel (default: darker)")
    g.add_argument("--segment", help="segment length for the segmented velocity (default 1mm)")
    g.add_argument("--fluid", choices=["auto", "newtonian", "power-law"], help="fluid model (default: decide from the data)")
    g.add_argument("--temperature", help="the liquid's temperature, e.g. 22C±0.5K: η is reported at it, and its "
                                         "tolerance enters the uncertainty budget")
    g.add_argument("--viscosity-tc", metavar="COEFF", help="the fluid's d ln η/dT, e.g. --viscosity-tc -2%%/K "
                                                          "(default: water's at --temperature)")
    g.add_argument("--density", help="the liquid's density, e.g. 1200kg/m^3, for its inertia and the entrance "
                                     "losses (default: water's at --temperature)")
    g.add_argument("--front-model", choices=["auto", "quasi-steady"],
                   help="auto: the front fitted with inertia and entrance losses where they take more than 0.1%% "
                        "of the drive; quasi-steady: never (default: auto)")


def setup_flags(args: argparse.Namespace) -> dict:
    keys = ["height", "width", "pressure", "tube", "surface_tension", "contact_angle", "fps", "scale",
            "inlet_offset", "inlet_at", "direction", "roi", "liquid", "segment", "fluid", "temperature",
            "viscosity_tc", "density", "front_model"]
    return {k: getattr(args, k) for k in keys}


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="frontrheo", description="Microfluidic front rheometry from filling videos.")
    parser.add_argument("--version", action="version", version=f"frontrheo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    a = _recording_command(sub, "analyze", "analyse one recording: x(t), v, τ_w, γ̇, η / K, n",
                           "output folder (default results/VIDEO-stem)")
    _finish(a, "no progress bar or summary table", cmd_analyze)
    i = _recording_command(sub, "inspect", "what analyze would see, in seconds: walls, band, axis, direction, inlet",
                           "output folder for inspect.png (default results/VIDEO-stem-inspect)")
    _finish(i, "print nothing", cmd_inspect)
    b = sub.add_parser("batch", help="analyse a folder or manifest of recordings; replicate statistics per group")
    b.add_argument("source", help="folder of recordings (with sidecars) or manifest CSV (video, group, setup columns)")
    add_setup_flags(b)
    b.add_argument("-o", "--out", help="output folder (default results/SOURCE-name)")
    b.add_argument("--jobs", type=int, help="local worker processes (default: all cores; 1: in this process)")
    b.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on this Dask distributed scheduler instead (it must be trusted: it runs what it is sent)")
    b.add_argument("--tls-ca-file", metavar="PEM", help="with --scheduler tls://...: the CA certificate")
    b.add_argument("--tls-cert", metavar="PEM", help="with --scheduler tls://...: this client's certificate")
    b.add_argument("--tls-key", metavar="PEM", help="with --scheduler tls://...: this client's private key")
    b.add_argument("--dashboard", metavar="ADDRESS",
                   help="serve the local cluster's Dask dashboard here, e.g. 127.0.0.1:8787 (default: none)")
    _finish(b, "no progress bar or summary table", cmd_batch)
    c = sub.add_parser("compare", help="compare a simulated run.h5 with theory and experiments (MSE, R², rheology)")
    c.add_argument("--sim", required=True, metavar="RUN.h5", help="simulated trace in the run.h5 format")
    c.add_argument("--exp", nargs="+", action="extend", metavar="RESULTS",
                   help="analyze/batch results folder(s) or front.csv file(s); replicates are averaged")
    c.add_argument("--group", help="with a batch folder of several groups: the group to compare")
    c.add_argument("--segment", help="segment length for the segmented velocity (default 1mm)")
    c.add_argument("-o", "--out", help="output folder (default results/compare-RUN-stem)")
    _finish(c, "no table on the terminal", cmd_compare)
    return parser


def _recording_command(sub, name: str, help: str, out_help: str) -> argparse.ArgumentParser:
    """A command on one recording (``analyze``, ``inspect``): the video, its setup flags
    and the output folder."""
    p = sub.add_parser(name, help=help)
    p.add_argument("video", help="AVI/MP4 video, multi-page TIFF, or folder of numbered images")
    add_setup_flags(p)
    p.add_argument("-o", "--out", help=out_help)
    return p


def _finish(p: argparse.ArgumentParser, quiet_help: str, func) -> None:
    """The flags every command ends with (``--quiet``, ``--debug``) and the function it runs."""
    p.add_argument("--quiet", action="store_true", help=quiet_help)
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.set_defaults(func=func)


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis import analyze_video
    from .config import resolve_setup
    from .output import write_results
    from .progress import Progress
    from .results_folder import check_target, safe_name
    from .summary_table import format_summary

    setup = resolve_setup(args.video, setup_flags(args))
    out = Path(args.out) if args.out else Path("results") / safe_name(Path(args.video).stem)
    check_target(out, "analyze", inputs=[Path(args.video)])
    with Progress("frames", quiet=args.quiet) as bar:
        analysis = analyze_video(args.video, setup, progress=bar.update)
    write_results(analysis, out)
    if not args.quiet:
        print(format_summary(analysis, out))
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    from .config import parse_values, setup_values, Setup
    from .inspect import format_inspection, inspect_recording, write_inspection
    from .results_folder import atomic_folder, check_target, safe_name

    values = setup_values(args.video, setup_flags(args))
    values.setdefault("height", "100um")  # inspecting needs no geometry but the width, for the scale
    setup = Setup(**parse_values(values)).checked()
    out = Path(args.out) if args.out else Path("results") / f"{safe_name(Path(args.video).stem)}-inspect"
    check_target(out, "inspect", inputs=[Path(args.video)])
    ins = inspect_recording(args.video, setup)
    with atomic_folder(out, "inspect", inputs=[Path(args.video)]) as tmp:
        write_inspection(ins, tmp / "inspect.png")
    if not args.quiet:
        print(format_inspection(ins, out))
    return 0


def cmd_batch(args) -> int:
    """``frontrheo batch SOURCE``: exit 0 when every recording succeeded, 1 otherwise."""
    from .batch import find_jobs, run_batch
    from .batch_groups import group_statistics, pressure_series, write_batch_outputs, write_pressure_series
    from .batch_summary import format_batch, format_pressure_series
    from .config import parse_values
    from .errors import SetupError
    from .progress import Progress

    parse_values(setup_flags(args))  # a bad flag is the command's error, before any work
    source = Path(args.source)
    out = Path(args.out) if args.out else Path("results") / (source.stem if source.is_file() else source.name)
    if args.jobs is not None and args.jobs < 1:
        raise SetupError(f"--jobs must be at least 1, got {args.jobs}")
    jobs = find_jobs(source, setup_flags(args), exclude=out)
    import importlib

    importlib.import_module("distributed")  # importing it sets its loggers' levels: override them after

    logging.getLogger("frontrheo").setLevel(logging.WARNING)  # per-recording chatter
    logging.getLogger("distributed").setLevel(logging.ERROR)  # cluster start-up and shutdown chatter
    with Progress("recordings", quiet=args.quiet, every=1) as bar:
        tls = {"ca_file": args.tls_ca_file, "cert": args.tls_cert, "key": args.tls_key}
        table = run_batch(jobs, out, args.jobs, args.scheduler, progress=bar.update,
                          tls=tls if any(tls.values()) else None, dashboard=args.dashboard)
    groups = group_statistics(table, out)
    write_batch_outputs(table, groups, out)
    series = pressure_series(table, jobs, out)
    write_pressure_series(series, out)
    if not args.quiet:
        print(format_batch(table, groups, out))
        print(format_pressure_series(series))
    return 0 if (table["status"] != "failed").all() else 1


def cmd_compare(args) -> int:
    """``frontrheo compare --sim run.h5 [--exp RESULTS ...] [--group G] [--segment L] [-o OUT]``."""
    from .compare import compare, format_comparison, write_comparison
    from .errors import UnitError
    from .results_folder import check_target
    from .units import parse_quantity

    out = Path(args.out) if args.out else Path("results") / f"compare-{Path(args.sim).stem}"
    check_target(out, "compare", inputs=[Path(args.sim), *map(Path, args.exp or [])])
    try:
        segment = None if args.segment is None else parse_quantity(args.segment, "length")
    except UnitError as exc:
        raise UnitError(f"--segment: {exc}") from None
    comp = compare(args.sim, args.exp or [], args.group, segment)
    write_comparison(comp, out)
    if not args.quiet:
        print(format_comparison(comp, out))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_Formatter())
    logging.basicConfig(level=logging.WARNING if getattr(args, "quiet", False) else logging.INFO,
                        handlers=[handler], force=True)
    _quiet_libraries()
    try:
        return args.func(args)
    except FrontrheoError as exc:
        if getattr(args, "debug", False):
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout's reader has gone (``| head``): nothing to tell it, nor the user
        sys.stdout = None  # so that Python's flush of stdout at exit does not raise it again
        return 141  # as a shell reports a command ended by SIGPIPE
    except Exception as exc:  # a bug, not bad input: still one line unless --debug
        if getattr(args, "debug", False):
            raise
        print(f"error: unexpected {type(exc).__name__}: {exc} (rerun with --debug for the traceback)", file=sys.stderr)
        return 3


class _Formatter(logging.Formatter):
    """Info lines as they are, warnings as ``warning: ...``."""

    def format(self, record: logging.LogRecord) -> str:
        msg = record.getMessage()
        return msg if record.levelno < logging.WARNING else f"{record.levelname.lower()}: {msg}"


def _quiet_libraries() -> None:
    for name in ("matplotlib", "PIL", "numexpr"):
        logging.getLogger(name).setLevel(logging.WARNING)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
