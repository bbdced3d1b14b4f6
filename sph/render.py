"""Rendering a run as a microscope video that ``frontrheo analyze`` reads like a recording
(``sph render run.h5 -o run.avi``).

An SPH run's frames are drawn from its particles (sph.particle_view): the fluid's positions
the run stored at its ``[output] frame_rate`` (sph.output ``/frames``; the shipped cases set
it), one frame each (or every m-th, for a rate m times lower), so that the meniscus, the wetted
shape and any bubble or lag are the simulation's and nothing is interpolated between frames.
A 3-D run is seen from the top (the liquid's thickness through the height); a 2-D slice shows
the slice itself, labelled as such. A lumped run has no particles, and an SPH run without
frames stored none: their frames are frontrheo's synthetic recording (frontrheo.synthetic) of
the x(t) trace at the video's rate, the meniscus the renderer's (said on stderr for an SPH run). The optics, dust and
noise are the synthetic renderer's either way. Dry warm-up frames come first, as a camera
started before the liquid arrives would record them. The run file then names the video and
its rendering parameters (``video_path``, ``video_fps``, ``video_t0_s``,
``video_inlet_offset_m``, ``video_px_per_m``: the frontrheo.runfile contract; and
``video_drawn_from``: "particles" or "trace").

Beside the video goes its sidecar TOML (``run.toml`` beside ``run.avi``, the setup keys of
:mod:`frontrheo.config`): the setup ``frontrheo compare`` analyses the video with
(:func:`frontrheo.compare.analysis_setup`, a 2-D slice as the channel without side walls),
in SI units with every digit, so that ``frontrheo analyze run.avi`` needs no flags and gives
compare's image-pipeline estimate. Its first line marks it as sph render's: an existing
video or sidecar is replaced only where that mark says sph render wrote it.

Every flag is range-checked and the video's size (frames × frame) bounded before a frame is
drawn; the video and the sidecar are written atomically (frontrheo.synthetic.write_video),
and a failure after the video is in place removes it. This module imports no Taichi.
"""
from __future__ import annotations

import ast
import logging
import math
import os
import re
import shutil
from pathlib import Path

import numpy as np

from frontrheo.config import sidecar_path
from frontrheo.runfile import Rendering, RunFile, read_run
from frontrheo.synthetic import Look, render_frames, write_video

from .errors import InputError
from .particle_view import render_particle_frames

log = logging.getLogger(__name__)

#: dry frames before the front enters the view: the tracker's warm-up needs them
LEAD_IN_FRAMES = 20
#: the formats sph render writes (frontrheo.synthetic.write_video), each a single file
VIDEO_SUFFIXES = (".avi", ".mp4", ".tif", ".tiff")
#: FFmpeg's AVI muxer drops frames above this rate (frontrheo.synthetic.write_video)
AVI_MAX_FPS = 1000.0
#: the first characters of every sidecar sph render writes: its mark
SIDECAR_MARK = "# sph render:"
#: bounds of the flags: a high-speed camera's rate, a frame side, the channel's width in the
#: image (the tracker needs two walls, a channel and a meniscus between them), the front
#: positions frontrheo.analysis needs, and the most pixels a video may hold (frames × frame:
#: 20 000 frames of 800 × 600)
MAX_FPS = 1e6
FRAME_SIDE = (16, 8192)
MIN_CHANNEL_PX = 20
MIN_FRONT_FRAMES = 5
MAX_VIDEO_PIXELS = 1e10


#: the frame rate of a lumped run's video where --fps is not given
DEFAULT_FPS = 500.0


def render_run(run_path: str | Path, video_path: str | Path, px_per_m: float = 200e3, fps: float | None = None,
               size: tuple[int, int] = (800, 600), inlet_offset: float = 0.0, seed: int = 0,
               progress=None) -> Rendering:
    """Render the run in ``run_path`` to ``video_path``, write its sidecar and record the
    video in the run file.

    ``px_per_m`` is the scale, ``fps`` the frame rate (None: the run's frame rate, or
    :data:`DEFAULT_FPS` for a lumped run), ``size`` (width, height) in px and ``inlet_offset``
    the distance [m] from the channel inlet to the frame's inlet-side edge.
    ``progress(frame, total)`` is called per frame. Returns the rendering recorded. Bad values
    and outputs that must not be replaced raise :class:`~sph.errors.InputError` before
    anything is written.
    """
    run_path, video_path = Path(run_path), Path(video_path)
    run = read_run(run_path)
    if not run.extra.get("completed", True):  # an sph run that stopped (a lumped run has no such attribute)
        raise InputError(f"{run_path}: the run did not complete (completed = false): its trace stops where the run "
                         "did; rerun the case, or render a run that completed")
    sidecar = sidecar_path(video_path)
    check_outputs(run_path, video_path, sidecar)
    stored = particle_frames(run_path, run)
    if stored is not None:
        fps, every = _frame_rate(stored["fps"], fps, run_path)
        times = stored["trace_times"][::every]
        n = LEAD_IN_FRAMES + len(times)
        _check_rate(fps, video_path.suffix.lower())
        if len(times) < MIN_FRONT_FRAMES:
            raise InputError(f"{run_path}: {len(times)} frames at {fps:g} fps, and the analysis needs at least "
                             f"{MIN_FRONT_FRAMES}")
        t0 = float(times[0]) - LEAD_IN_FRAMES / fps
    else:
        fps = DEFAULT_FPS if fps is None else fps
        n = _frame_count(run, fps, video_path.suffix.lower())
        t0 = float(run.t_s[0]) - LEAD_IN_FRAMES / fps
    _check_size(size, n)
    t = t0 + np.arange(n) / fps
    x = np.interp(t, run.t_s, run.x_m, left=np.nan, right=np.nan)
    slice_ = run.generator == "sph-2d"
    drawn = run.height_m if slice_ and stored is not None else run.width_m  # the channel across the image
    _check_view(run, px_per_m, size, inlet_offset, x, drawn)
    width_px, height_px = size
    look = Look(width_px=width_px, height_px=height_px, px_per_m=px_per_m, channel_width=drawn,
                inlet_offset=inlet_offset, seed=seed)
    rendering = Rendering(fps=fps, path=video_path, t0_s=t0, inlet_offset_m=inlet_offset, px_per_m=px_per_m)
    setup_text = sidecar_text(run, rendering, run_path.name, stored is not None)
    if stored is not None:
        positions = [None] * LEAD_IN_FRAMES + list(stored["positions"](every))
        frames = render_particle_frames(positions, 2 if slice_ else 3, stored["spacing"], run.height_m,
                                        stored["h"], look)
    else:
        frames = render_frames(x, look)
    if progress is not None:
        frames = _counting(frames, progress, n)
    write_video(video_path, frames, fps, look)
    try:
        _write_atomically(sidecar, setup_text)
        _record(run_path, rendering, "particles" if stored is not None else "trace")
    except BaseException:
        video_path.unlink(missing_ok=True)  # a video whose sidecar or record failed is not complete
        raise
    return rendering


def particle_frames(run_path: Path, run: RunFile) -> dict | None:
    """An SPH run's particle frames (sph.output ``/frames``): their rate, trace times, the
    spacing, the smoothing length and ``positions(every)``, which yields every ``every``-th
    frame's fluid positions; None for a lumped run or an SPH run without frames (said on
    stderr: its video shows the trace)."""
    if run.generator not in ("sph-2d", "sph-3d"):
        return None
    import h5py

    with h5py.File(run_path, "r") as f:
        fps = float(f.attrs.get("case_frame_rate_fps", math.nan))
        keys = sorted(f["frames"]) if "frames" in f else []
        if not keys or not math.isfinite(fps):
            log.warning("%s has no particle frames: the video shows its x(t) trace with the renderer's "
                        "meniscus, not the simulation's; give the case [output] frame_rate (e.g. "
                        "\"1000fps\") and run it again for frames drawn from the particles", run_path)
            return None
        times = np.array([f["frames"][k].attrs["trace_time_s"] for k in keys])
        spacing, h = float(f.attrs["spacing_m"]), float(f.attrs["smoothing_length_m"])

    def positions(every: int):
        with h5py.File(run_path, "r") as f:
            for k in keys[::every]:
                yield f["frames"][k]["x_m"][()]
    return {"fps": fps, "trace_times": times, "spacing": spacing, "h": h, "positions": positions}


def _frame_rate(stored: float, fps: float | None, run_path: Path) -> tuple[float, int]:
    """The video's rate and the stride through the stored frames: the run's rate, or one that
    divides it (every m-th frame)."""
    if fps is None:
        return stored, 1
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise InputError(f"--fps {fps:g} is outside the range (0, {MAX_FPS:g}] fps")
    every = round(stored / fps)
    if every < 1 or abs(stored / every - fps) > 1e-9 * fps:
        raise InputError(f"--fps {fps:g}: {run_path} has frames at {stored:g} fps; the video takes them all or "
                         f"every m-th (--fps {stored:g}, {stored / 2:g}, {stored / 3:g}, ...)")
    return stored / every, every


def check_outputs(run_path: Path, video: Path, sidecar: Path) -> None:
    """Refuse outputs that sph render must not write: an unknown format, a folder, a missing
    or read-only folder, a run file it cannot record into, a sidecar it did not write, or an
    existing video without its sidecar (not rendered by sph render)."""
    if video.is_dir():
        raise InputError(f"-o {video}: is a folder; give the video's name, e.g. {video / 'run.avi'}")
    if video.suffix.lower() not in VIDEO_SUFFIXES:
        raise InputError(f"-o {video}: a video's name ends in {', '.join(VIDEO_SUFFIXES)}")
    folder = video.parent
    if not folder.is_dir():
        raise InputError(f"-o {video}: the folder {folder} does not exist")
    for where in {folder, run_path.parent}:
        if not os.access(where, os.W_OK | os.X_OK):
            raise InputError(f"cannot write into the folder {where}")
    if not os.access(run_path, os.W_OK):
        raise InputError(f"{run_path}: read-only, and sph render records the video in it")
    if video.exists() and video.samefile(run_path):
        raise InputError(f"-o {video}: is the run file itself")
    described = _described_video(sidecar)
    if sidecar.exists() and described is None:
        raise InputError(f"-o {video}: {sidecar} exists and was not written by sph render (the video's "
                         "sidecar goes there); move it or choose another name")
    if described is not None and described != video.name:
        raise InputError(f"-o {video}: {sidecar.name} is the sidecar sph render wrote for {described!r}, which "
                         "would then be left with another video's setup; choose another name")
    if video.exists() and described != video.name:
        raise InputError(f"-o {video}: exists and has no sidecar of sph render's beside it, so sph render "
                         "did not write it; remove it or choose another name")


def _described_video(sidecar: Path) -> str | None:
    """The name of the video that ``sidecar`` is the setup of, as its first line (sph render's
    mark) says; "" for a mark without a readable name, None for a file sph render did not write."""
    try:
        with open(sidecar, "rb") as fh:
            first = fh.readline(4096).decode("utf-8", "replace")
    except OSError:
        return None
    if not first.startswith(SIDECAR_MARK):
        return None
    m = re.match(re.escape(SIDECAR_MARK) + r" the setup of ('(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\"), rendered", first)
    try:
        return str(ast.literal_eval(m.group(1))) if m else ""
    except (ValueError, SyntaxError):
        return ""


def _check_rate(fps: float, suffix: str) -> None:
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise InputError(f"--fps {fps:g} is outside the range (0, {MAX_FPS:g}] fps")
    if suffix == ".avi" and fps > AVI_MAX_FPS:
        raise InputError(f"--fps {fps:g}: an AVI keeps at most {AVI_MAX_FPS:g} fps; write a .tif instead")


def _frame_count(run: RunFile, fps: float, suffix: str) -> int:
    """Frames of the video: the lead-in and one per 1/fps of the trace."""
    _check_rate(fps, suffix)
    span = float(run.t_s[-1] - run.t_s[0])
    front = math.floor(span * fps) + 1
    if front < MIN_FRONT_FRAMES:
        raise InputError(f"--fps {fps:g}: the run's {span:.4g} s give {front} frames of the front, "
                         f"and its analysis needs at least {MIN_FRONT_FRAMES}")
    return LEAD_IN_FRAMES + front


def _check_size(size, frames: int) -> None:
    """Each frame side within FRAME_SIDE, and the video within MAX_VIDEO_PIXELS."""
    low, high = FRAME_SIDE
    if len(size) != 2 or not all(isinstance(s, int) and low <= s <= high for s in size):
        raise InputError(f"--size {'x'.join(map(str, size))}: each side must be {low}-{high} px")
    pixels = float(frames) * size[0] * size[1]
    if pixels > MAX_VIDEO_PIXELS:
        raise InputError(f"{frames} frames of {size[0]}x{size[1]} px make {pixels:.3g} px, more than the "
                         f"{MAX_VIDEO_PIXELS:.3g} a video may hold; lower --fps or --size")


def _check_view(run: RunFile, px_per_m: float, size, inlet_offset: float, x: np.ndarray, drawn: float) -> None:
    """The scale must draw the channel (``drawn`` [m] across the image) within the frame, and
    the front (at ``x`` [m], one per frame) must be in view in MIN_FRONT_FRAMES frames."""
    width_px, height_px = size
    if not (math.isfinite(px_per_m) and px_per_m > 0):
        raise InputError(f"--scale {px_per_m * 1e-3:g} px/mm must be positive")
    across = drawn * px_per_m
    if across < MIN_CHANNEL_PX:
        raise InputError(f"--scale {px_per_m * 1e-3:g} px/mm draws the {drawn * 1e3:g} mm wide channel "
                         f"{across:.3g} px wide; the tracker needs at least {MIN_CHANNEL_PX} px")
    if across > 0.9 * height_px:
        raise InputError(f"a {drawn * 1e3:g} mm wide channel at {px_per_m * 1e-3:g} px/mm does not fit "
                         f"{height_px} px high frames")
    if not (math.isfinite(inlet_offset) and inlet_offset >= 0):
        raise InputError(f"--inlet-offset {inlet_offset * 1e3:g} mm must be ≥ 0")
    view = (inlet_offset, inlet_offset + width_px / px_per_m)
    shown = int(np.count_nonzero((x > view[0]) & (x < view[1])))
    if shown < MIN_FRONT_FRAMES:
        raise InputError(f"the front is in view ({view[0] * 1e3:g}-{view[1] * 1e3:g} mm from the inlet) in {shown} "
                         f"frames, and its analysis needs at least {MIN_FRONT_FRAMES}: change --inlet-offset, "
                         "--scale or --fps")


def sidecar_text(run: RunFile, r: Rendering, run_name: str, particles: bool = False) -> str:
    """The sidecar TOML of the rendering ``r`` of ``run`` (drawn from its ``particles`` or
    from its trace): the setup compare analyses it with, in SI units and every digit (repr),
    so that it reads back exactly."""
    from frontrheo.compare import analysis_setup

    s = analysis_setup(run, fps=r.fps, inlet_offset=r.inlet_offset_m, scale=r.px_per_m)

    def q(value: float, unit: str) -> str:
        return f'"{float(value)!r}{unit}"'

    lines = [f"{SIDECAR_MARK} the setup of {r.path.name!r}, rendered from {run_name!r}; "
             "`frontrheo analyze` reads it, and the next sph render of the video replaces it"]
    lines.append("# frames drawn from the run's particles (sph.particle_view)" if particles else
                 "# frames drawn from the run's x(t) trace (frontrheo.synthetic)")
    if run.generator == "sph-2d":
        lines.append("# a 2-D slice: the channel without side walls of frontrheo.compare.analysis_setup"
                     + (f"; the video shows the slice, {run.height_m * 1e6:g} um high" if particles else ""))
    keys = {"height": q(s.height, "m"), "width": q(s.width, "m")}
    if s.pressure is not None:
        keys["pressure"] = q(s.pressure, "Pa")
    keys["tube"] = "[" + ", ".join(f'"{float(t.length)!r}m:{float(t.radius)!r}m"' for t in s.tubes) + "]"
    if s.surface_tension is not None:
        keys["surface_tension"] = q(s.surface_tension, "N/m")
        keys["contact_angle"] = q(s.contact_angle, "rad")
    keys.update(fps=repr(float(s.fps)), scale=q(s.scale, "px/m"), inlet_offset=q(s.inlet_offset, "m"),
                front_model=f'"{s.front_model}"')
    if s.density is not None:
        keys["density"] = q(s.density, "kg/m^3")
    if not s.side_walls:
        keys["side_walls"] = "false"
    return "\n".join(lines + [f"{k} = {v}" for k, v in keys.items()]) + "\n"


def _write_atomically(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _counting(frames, progress, total):
    for k, f in enumerate(frames):
        progress(k, total)
        yield f


def _record(run_path: Path, r: Rendering, drawn_from: str) -> None:
    """Write the rendering's attributes into the run file atomically (copy, edit, rename)."""
    import h5py

    video = os.path.relpath(r.path.resolve(), run_path.resolve().parent)
    tmp = run_path.with_name(f".{run_path.name}.{os.getpid()}.tmp")
    try:
        shutil.copyfile(run_path, tmp)
        with h5py.File(tmp, "r+") as h5:
            h5.attrs.update({"video_path": video, "video_fps": r.fps, "video_t0_s": r.t0_s,
                             "video_inlet_offset_m": r.inlet_offset_m, "video_px_per_m": r.px_per_m,
                             "video_drawn_from": drawn_from})
        os.replace(tmp, run_path)
    finally:
        tmp.unlink(missing_ok=True)
