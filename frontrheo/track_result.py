"""What the front tracker hands on — the trace (:class:`TrackResult`) and one frame for a
person to check (:class:`Overlay`) — and its refusal of a trace that is not a filling front
(:func:`filling_positions`), with what was seen."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .calibration import ChannelBand
from .errors import TrackingError
from .tracker_settings import TrackerSettings
from .view import raw_direction


@dataclass
class Overlay:
    """One tracked frame for a person to check: the image, the rows and their edges (u,
    image coordinates) and the leading edge."""

    frame: int
    image: np.ndarray
    rows: np.ndarray
    edges: np.ndarray
    tip_u: float


@dataclass
class TrackResult:
    """Positions of the front, px from the image's inlet-side edge, per tracked frame;
    ``inlet_px`` is where the channel begins on that scale (None: at the image's edge,
    or as the caller says), ``inlet_source`` how it was found."""

    frame: np.ndarray
    x_px: np.ndarray
    x_err_px: np.ndarray
    direction: str
    band: ChannelBand
    frames_read: int
    end_reason: str
    width_px: int
    overlay: Overlay | None = field(default=None, repr=False)
    inlet_px: float | None = None
    inlet_source: str = "image edge"
    kymograph: np.ndarray | None = field(default=None, repr=False)  # frames × u from frame 0, band mean grey level
    rows_per_edge: int = 1


def refusal(what: str, band: ChannelBand, direction: str | None, axis: str) -> TrackingError:
    """The error for a recording whose trace is refused: ``what`` was wrong, and what the
    tracker found (walls, direction), so that a person knows where to look; as in the
    recording, whose channel ``axis`` the tracker's view turned horizontal where vertical."""
    across = "columns" if axis == "vertical" else "rows"  # the quarter turn takes a row v to the column x = v
    walls = (f"walls found (band {across} {band.rows.start}–{band.rows.stop - 1}, tilt {band.tilt_deg:.2f}°)"
             if band.found else "no walls found (whole image)")
    seen = "not seen" if direction is None else raw_direction(axis, direction)
    return TrackingError(f"{what}: {walls}, {axis} axis, direction {seen}; "
                         "run frontrheo inspect on the recording to see what was found")


def filling_positions(x: list[float], s: TrackerSettings, band: ChannelBand, direction: str | None,
                      width: int, receding: int, detections: int) -> np.ndarray:
    """The tracked positions ``x`` as an array once they are a filling front's; otherwise
    the refusal: a region of the other sign grew from an end in more frames (``receding``)
    than the front was detected in (``detections``), no position at all, a travel under
    ``s.min_travel`` of the view's ``width`` (10 px at least), or no consistent advance (a net
    retreat, or a fall behind the furthest position reached by more than half the net advance)."""
    other = "brighter" if s.liquid == "darker" else "darker"
    if receding >= max(3, s.lost_frames) and receding > detections:
        raise refusal(f"the liquid recedes: a region {other} than the background grows from an end of "
                      f"the channel (if the liquid looks {other} than the dry channel, pass --liquid {other})",
                      band, direction, s.axis)
    if not x:
        raise refusal("no front found in view", band, direction, s.axis)
    x = np.asarray(x)
    need = max(10.0, s.min_travel * width)
    travel = float(np.ptp(x))
    if travel < need:
        raise refusal(f"the front never moves far enough: the best candidate moved {travel:.1f} px "
                      f"over {len(x)} frames (at least {need:.0f} px needed)", band, direction, s.axis)
    rise = float(x[-1] - x[0])
    back = float(np.max(np.maximum.accumulate(x) - x))  # a slow front's noise steps back often, never far
    if rise <= 0 or back > 0.5 * rise:
        raise refusal(f"what was tracked does not advance consistently (net {rise:+.1f} px, at one point "
                      f"{back:.1f} px behind the furthest it had reached)", band, direction, s.axis)
    return x
