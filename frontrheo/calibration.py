"""Finding the channel in the image: its two walls, the band between them, the scale.

The channel runs along the image's x axis (rows are across the width w). In a top view
its two side walls are the strongest horizontal features of the background image: dark
or bright lines, or steps. The row profile's gradient, smoothed so that both flanks of a
thin wall line merge into one peak, has its two strongest peaks at the walls; each is
located to sub-pixel precision by fitting a step-plus-line model, then followed across
the image in blocks of columns and fitted with a line. The lines give the channel's tilt
(reported, not corrected: positions are taken along image rows; fine up to about 2°) and
the width in px, whose ratio to the channel width gives the scale when the user gives none.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.optimize import OptimizeWarning, curve_fit
from scipy.special import ndtr

from .errors import TrackingError


@dataclass(frozen=True)
class ChannelBand:
    """Wall rows ``top`` < ``bottom`` at the image's middle column (sub-pixel), the
    channel's tilt against the image rows, and the ``rows`` slice the tracker works in
    (between the walls over the whole image width, less a margin on each side)."""

    top: float
    bottom: float
    rows: slice
    found: bool  # False when the walls were not found and the whole frame is used
    tilt_deg: float = 0.0

    @property
    def width_px(self) -> float:
        """Channel width in px, perpendicular to the walls."""
        return (self.bottom - self.top) * float(np.cos(np.radians(self.tilt_deg)))


def find_channel(image: np.ndarray, margin_frac: float = 0.12, min_frac: float = 0.2) -> ChannelBand:
    """Locate the channel's walls in a (background) image.

    Candidate wall rows come from the whole image's row profile; each wall is then followed
    across the image in blocks of columns and fitted with a straight line, which gives the
    tilt and a width that a tilted channel does not inflate. ``margin_frac`` of the band
    is left out next to each wall (wall lines, the meniscus' contact with the side walls,
    camera jitter). Walls closer than ``min_frac`` of the image height count as one.
    Without two clear walls the whole frame is the band and ``found`` is False.
    """
    h, w = image.shape
    profile = image.astype(np.float64).mean(axis=1)
    grad = np.abs(np.gradient(gaussian_filter1d(profile, 1.0)))
    edge = gaussian_filter1d(grad, 2.0)
    noise = np.median(edge) + 1e-9
    peaks: list[int] = []
    for i in np.argsort(edge)[::-1]:
        if edge[i] < 6.0 * noise:
            break
        if all(abs(int(i) - p) >= min_frac * h for p in peaks) and 2 <= i < h - 2:
            peaks.append(int(i))
        if len(peaks) == 2:
            break
    if len(peaks) < 2:
        return ChannelBand(0.0, float(h - 1), slice(0, h), False)
    (top_a, top_b), (bot_a, bot_b) = sorted((_follow_wall(image, p) for p in peaks), key=lambda line: line[0])
    mid = 0.5 * (w - 1)
    top, bottom = top_a + top_b * mid, bot_a + bot_b * mid
    if bottom - top < min_frac * h:  # both candidates led to the same wall
        return ChannelBand(0.0, float(h - 1), slice(0, h), False)
    tilt = float(np.degrees(np.arctan(0.5 * (top_b + bot_b))))
    margin = max(2.0, margin_frac * (bottom - top))
    top_max = top_a + max(0.0, top_b * (w - 1))
    bot_min = bot_a + min(0.0, bot_b * (w - 1))
    rows = slice(int(np.ceil(top_max + margin)), int(np.floor(bot_min - margin)) + 1)
    if rows.stop - rows.start < 4:
        raise TrackingError(f"channel band between rows {top:.1f} and {bottom:.1f} is too narrow to track")
    return ChannelBand(top, bottom, rows, True, tilt)


def _follow_wall(image: np.ndarray, start_row: int, block: int = 40) -> tuple[float, float]:
    """Line row = a + b·column through a wall, followed block by block from the middle of
    the image outwards, each block refined near its neighbour's row."""
    w = image.shape[1]
    starts = np.arange(0, max(w - block, 0) + 1, block)
    profiles = [image[:, s:s + block].astype(np.float64).mean(axis=1) for s in starts]
    mid = len(starts) // 2
    rows = np.empty(len(starts))
    rows[mid] = _refine_wall(profiles[mid], start_row, reach=25)
    for order in (range(mid + 1, len(starts)), range(mid - 1, -1, -1)):
        prev = mid
        for k in order:
            rows[k] = _refine_wall(profiles[k], int(round(rows[prev])))
            prev = k
    if len(starts) < 2:
        return float(rows[0]), 0.0
    b, a = np.polyfit(starts + 0.5 * (block - 1), rows, 1)
    return float(a), float(b)


def _refine_wall(profile: np.ndarray, i: int, reach: int = 10) -> float:
    """Sub-pixel wall row near ``i``.

    Fits a step with a line on it, a + b Φ((y − c)/s) + d exp(−(y − c)²/(2 s₂²)), sharing
    the centre c: a pure step (d = 0), a pure dark or bright line (b = 0) and a wall line
    between two different grey levels all give an unbiased c.
    """
    lo, hi = max(i - reach, 0), min(i + reach + 1, len(profile))
    y = np.arange(lo, hi, dtype=float)
    seg = profile[lo:hi]
    left, right = seg[:3].mean(), seg[-3:].mean()
    bump = seg[np.argmax(np.abs(seg - 0.5 * (left + right)))] - 0.5 * (left + right)

    def model(yy, a, b, c, s, d, s2):
        return a + b * ndtr((yy - c) / s) + d * np.exp(-0.5 * ((yy - c) / s2) ** 2)

    p0 = [left, right - left, float(i), 1.5, bump, 2.0]
    try:
        with warnings.catch_warnings():  # the covariance is not used
            warnings.simplefilter("ignore", OptimizeWarning)
            p, _ = curve_fit(model, y, seg, p0=p0, maxfev=4000)
    except RuntimeError:
        return float(i)
    c = float(p[2])
    return c if lo <= c <= hi else float(i)


def _subpixel_peak(y: np.ndarray, i: int) -> float:
    """Vertex of the parabola through y[i-1], y[i], y[i+1]."""
    a, b, c = y[i - 1], y[i], y[i + 1]
    den = a - 2 * b + c
    return float(i + (0.5 * (a - c) / den if den != 0 else 0.0))
