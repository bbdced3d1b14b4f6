"""``frontrheo inspect VIDEO``: what analyze would see, in seconds, without tracking.

The survey of :mod:`frontrheo.survey` (a dozen frames read by seeking) gives the view,
the walls, the band, the direction and where the liquid starts; :func:`write_inspection`
draws them on the first frame as recorded, beside the warm-up background and the change
(with the liquid's sign) at frames spread over the recording, and :func:`format_inspection`
prints the setup analyze would use. The first thing to run on a new camera setup.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import Setup
from .survey import Survey, changes, survey
from .tracker_settings import TrackerSettings
from .video import open_frames


@dataclass
class Inspection:
    source: Path
    survey: Survey
    setup: Setup
    fps: float | None
    n_frames: int
    scale: float | None  # px/m: given, or from the walls; None without either
    scale_source: str


def inspect_recording(path: str | Path, setup: Setup) -> Inspection:
    """Survey the recording at ``path`` as analyze would."""
    source = open_frames(path)
    look = survey(source, TrackerSettings().warmup, setup.liquid, setup.direction, setup.roi)
    if setup.scale is not None:
        scale, how = setup.scale, "given"
    elif look.band.found:
        scale, how = look.band.width_px / setup.wall_distance, "channel walls"
    else:
        scale, how = None, "none: no walls found, pass --scale"
    return Inspection(Path(path), look, setup, setup.fps or source.fps, source.n_frames, scale, how)


def format_inspection(ins: Inspection, out: Path | None = None) -> str:
    """The setup analyze would use, for the terminal."""
    s, v, b = ins.survey, ins.survey.view, ins.survey.band
    moving = {"left-to-right": "left to right", "right-to-left": "right to left"}.get(s.direction or "", "not seen")
    if v.axis == "vertical" and s.direction:
        moving = "up" if s.direction == "left-to-right" else "down"
    lines = [f"frontrheo inspect — {ins.source}: {ins.n_frames or 'unknown number of'} frames, "
             f"{'%g fps' % ins.fps if ins.fps else 'no frame rate (pass --fps)'}",
             f"  channel axis {v.axis} (from the {s.axis_source}); the liquid moves {moving}",
             "  walls: " + (f"found, band rows {b.rows.start}–{b.rows.stop - 1} of the levelled image, "
                             f"{b.width_px:.1f} px apart, tilt {v.tilt_deg:+.2f}° (rotated level)" if b.found
                             else "not found (the whole image is tracked)"),
             "  scale: " + (f"{ins.scale * 1e-3:.2f} px/mm ({ins.scale_source})" if ins.scale
                             else ins.scale_source)]
    for said in (s.several_channels(), s.lines_not_walls(), s.sign_hint(ins.setup.liquid)):
        if said:
            lines.append(f"  {said}")
    if v.roi is not None:
        lines.append(f"  region of interest: x, y, w, h = {', '.join(map(str, v.roi))} px")
    if v.channel is not None:
        lines.append(f"  colour: read in the {'BGR'[v.channel]} channel" + (" (inverted)" if v.invert else ""))
    walls_in_view = b.found and (b.start > 0.05 * v.shape[1] or b.stop < 0.95 * v.shape[1])
    if walls_in_view:
        lines.append(f"  the walls run from u = {b.start:.0f} to {b.stop:.0f} px: an inlet in view is measured "
                     "from where they begin")
    if s.wet_until is not None:
        lines.append(f"  a region is wet from the first frame up to u = {s.wet_until:.0f} px: " +
                     ("the liquid is tracked from there" if b.found else "x is measured from where the front leaves it"))
    lines.append(f"  the liquid is taken to look {ins.setup.liquid} than the dry channel (--liquid)")
    if out is not None:
        lines.append(f"  written: {out}/inspect.png")
    return "\n".join(lines)


def write_inspection(ins: Inspection, path: str | Path) -> Path:
    """inspect.png: the first frame as recorded with the band, axis and inlet found; the
    warm-up background and the change at frames spread over the recording, in the
    tracker's view."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    s, v, b = ins.survey, ins.survey.view, ins.survey.band
    samples = s.samples[:: max(len(s.samples) // 4, 1)][:4]
    fig = plt.figure(figsize=(12, 8.5), constrained_layout=True)
    gs = fig.add_gridspec(2 + (len(samples) + 1) // 2, 2)
    ax = fig.add_subplot(gs[0:2, 0])
    first = ins.survey.first_raw
    ax.imshow(first[..., ::-1] if first.ndim == 3 else first, cmap="gray", vmin=0, vmax=255)
    h, w = v.shape
    for row, style in ((b.rows.start, "y--"), (b.rows.stop - 1, "y--"), (0.5 * (b.rows.start + b.rows.stop), "c-")):
        x, y = v.to_raw([0, w - 1], [row, row])
        ax.plot(x, y, style, lw=1.2 if style == "c-" else 0.8)
    if s.direction is not None:
        x, y = v.to_raw([0.2 * w, 0.45 * w] if s.direction == "left-to-right" else [0.8 * w, 0.55 * w],
                        [0.5 * (b.rows.start + b.rows.stop)] * 2)
        ax.annotate("", xy=(x[1], y[1]), xytext=(x[0], y[0]), arrowprops=dict(color="c", width=2))
    start = s.wet_until if s.wet_until is not None else None
    if b.found:  # the inlet, where the walls begin (or the image's edge)
        if s.direction == "right-to-left":
            start = b.stop if b.stop < 0.95 * w else None
        else:
            start = b.start if b.start > 0.05 * w else None
    if start is not None:
        x, y = v.to_raw([start, start], [b.rows.start, b.rows.stop - 1])
        ax.plot(x, y, "m-", lw=2, label="inlet (x = 0)")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_title("first frame as recorded: band (yellow), axis and direction (cyan)", fontsize=9)
    ax.set_axis_off()
    ax = fig.add_subplot(gs[0:2, 1])
    ax.imshow(s.background, cmap="gray", vmin=0, vmax=255)
    ax.set_title("warm-up background, as tracked (channel horizontal, levelled)", fontsize=9)
    ax.set_axis_off()
    sign = -1.0 if ins.setup.liquid == "darker" else 1.0
    deltas = changes(s.background, [img for _, img in samples], sign)
    for k, ((index, _), d) in enumerate(zip(samples, deltas)):
        ax = fig.add_subplot(gs[2 + k // 2, k % 2])
        ax.imshow(np.clip(d, -20, 20), cmap="RdBu_r", vmin=-20, vmax=20)
        ax.set_title(f"frame {index}: change against the background (liquid's sign red)", fontsize=9)
        ax.set_axis_off()
    fig.suptitle(f"{ins.source.name}: what frontrheo analyze will see", fontsize=11)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return Path(path)
