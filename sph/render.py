"""Rendering a run as a top-view microscope video that ``frontrheo analyze`` reads like a
recording (``sph render run.h5 -o run.avi``).

The look is frontrheo's synthetic renderer (:mod:`frontrheo.synthetic`: channel walls, wet
region, curved meniscus, blur, vignetting, dust, noise); the front's leading edge in each
frame is the run's x(t) trace resampled at the video's frame rate. A 2-D slice carries no
information across the width, so the meniscus shape across it is the renderer's, not the
simulation's. Dry warm-up frames come first, as a camera started before the liquid
arrives would record them. The run file then names the video and its rendering
parameters (``video_path``, ``video_fps``, ``video_t0_s``, ``video_inlet_offset_m``,
``video_px_per_m``: the frontrheo.runfile contract).
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from frontrheo.runfile import Rendering, read_run
from frontrheo.synthetic import Look, render_frames, write_video

#: dry frames before the front enters the view: the tracker's warm-up needs them
LEAD_IN_FRAMES = 20


def render_run(run_path: str | Path, video_path: str | Path, px_per_m: float = 200e3, fps: float = 500.0,
               size: tuple[int, int] = (800, 600), inlet_offset: float = 0.0, seed: int = 0,
               progress=None) -> Rendering:
    """Render the run in ``run_path`` to ``video_path`` and record it in the run file.

    ``px_per_m`` is the scale, ``fps`` the frame rate, ``size`` (width, height) in px and
    ``inlet_offset`` the distance [m] from the channel inlet to the frame's inlet-side
    edge. ``progress(frame, total)`` is called per frame. Returns the rendering recorded.
    """
    run = read_run(run_path)
    width_px, height_px = size
    if run.width_m * px_per_m > 0.9 * height_px:
        raise ValueError(f"a {run.width_m * 1e3:g} mm wide channel at {px_per_m * 1e-3:g} px/mm does not fit "
                         f"{height_px} px high frames")
    t0 = float(run.t_s[0]) - LEAD_IN_FRAMES / fps
    n = int(np.floor((run.t_s[-1] - t0) * fps)) + 1
    t = t0 + np.arange(n) / fps
    x = np.interp(t, run.t_s, run.x_m, left=np.nan, right=np.nan)
    look = Look(width_px=width_px, height_px=height_px, px_per_m=px_per_m, channel_width=run.width_m,
                inlet_offset=inlet_offset, seed=seed)
    frames = render_frames(x, look)
    if progress is not None:
        frames = _counting(frames, progress, n)
    video_path = Path(video_path)
    write_video(video_path, frames, fps, look)
    rendering = Rendering(fps=fps, path=video_path, t0_s=t0, inlet_offset_m=inlet_offset, px_per_m=px_per_m)
    _record(Path(run_path), rendering)
    return rendering


def _counting(frames, progress, total):
    for k, f in enumerate(frames):
        progress(k, total)
        yield f


def _record(run_path: Path, r: Rendering) -> None:
    """Write the rendering's attributes into the run file atomically (copy, edit, rename)."""
    import h5py

    video = os.path.relpath(r.path.resolve(), run_path.resolve().parent)
    tmp = run_path.with_name(f".{run_path.name}.{os.getpid()}.tmp")
    shutil.copyfile(run_path, tmp)
    try:
        with h5py.File(tmp, "r+") as h5:
            h5.attrs.update({"video_path": video, "video_fps": r.fps, "video_t0_s": r.t0_s,
                             "video_inlet_offset_m": r.inlet_offset_m, "video_px_per_m": r.px_per_m})
        os.replace(tmp, run_path)
    finally:
        tmp.unlink(missing_ok=True)
