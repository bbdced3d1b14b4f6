"""Finding the channel in the image: its two walls, the band between them, the scale.

The channel runs along the image's x axis (rows are across the width w): the caller
turns the image so (:mod:`frontrheo.view`). In a top view its two side walls are the
strongest horizontal features of the background image: dark or bright lines, or steps.
The row profile's gradient, smoothed so that both flanks of a thin wall line merge into
one peak and taken along the walls' slope (a tilted wall smears over many rows of the plain
profile), has its two strongest peaks at the walls; each is located to sub-pixel
precision by fitting a step-plus-line model, then followed across the image in blocks of
columns. A line is fitted through the blocks where the wall is present (an inlet port or
a reservoir in view has no walls): it gives the channel's tilt, which the caller turns
away, the width in px, whose ratio to the channel width gives the scale when the user
gives none, and the columns where the walls begin and end.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d, uniform_filter1d
from scipy.optimize import OptimizeWarning, curve_fit
from scipy.special import ndtr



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
    strength: float = 0.0  # the weaker wall's edge signal over the profile's median
    start: float = 0.0  # where both walls begin (u, the boundary of their first column; 0: the image's edge)
    stop: float = 0.0  # where they end

    @property
    def width_px(self) -> float:
        """Channel width in px, perpendicular to the walls."""
        return (self.bottom - self.top) * float(np.cos(np.radians(self.tilt_deg)))


def find_channel(image: np.ndarray, margin_frac: float = 0.12, min_frac: float = 0.05,
                 not_walls: tuple[float, ...] = ()) -> ChannelBand:
    """Locate the channel's walls in a (background) image.

    Candidate wall rows come from the whole image's row profile; each wall is then followed
    across the image in blocks of columns and fitted with a straight line, which gives the
    tilt and a width that a tilted channel does not inflate. ``margin_frac`` of the band
    is left out next to each wall (wall lines, the meniscus' contact with the side walls,
    camera jitter). Walls closer than ``min_frac`` of the image height (or 12 px) count as one.
    Lines within 3 px of a row in ``not_walls`` (at the middle column) are passed over (lines the liquid covers on
    both sides: electrodes along the channel). Without two clear walls the whole frame is the band and ``found`` is False.
    """
    h, w = image.shape
    edge = wall_signal(image)
    noise = np.median(edge) + 1e-9
    sep = max(min_frac * h, 12)
    mid = 0.5 * (w - 1)
    none = ChannelBand(0.0, float(h - 1), slice(0, h), False, stop=float(w - 1))
    walls: list[_Wall] = []
    peaks: list[int] = []
    for i in np.argsort(edge)[::-1]:  # the strongest distinct walls (a tilted wall smears into several peaks)
        if edge[i] < 6.0 * noise or len(peaks) >= 8:
            break
        if not (2 <= i < h - 2) or any(abs(int(i) - p) < 3 for p in peaks):
            continue
        peaks.append(int(i))
        wall = _follow_wall(image, int(i))
        if any(abs(wall.a + wall.b * mid - r) < 3 for r in not_walls):
            continue
        if all(abs((wall.a + wall.b * mid) - (o.a + o.b * mid)) >= sep for o in walls):
            walls.append(wall)
            if len(walls) == 2:
                break
    if len(walls) < 2:
        return none
    top, bot = sorted(walls, key=lambda wall: wall.a + wall.b * mid)
    top_mid, bottom_mid = top.a + top.b * mid, bot.a + bot.b * mid
    tilt = float(np.degrees(np.arctan(0.5 * (top.b + bot.b))))
    margin = max(2.0, margin_frac * (bottom_mid - top_mid))
    top_max = top.a + max(0.0, top.b * (w - 1))
    bot_min = bot.a + min(0.0, bot.b * (w - 1))
    rows = slice(int(np.ceil(top_max + margin)), int(np.floor(bot_min - margin)) + 1)
    if rows.stop - rows.start < 4:  # too narrow to track between them: not a channel's walls
        return none
    strength = float(min(edge[int(np.clip(round(r), 0, h - 1))] for r in (top_mid, bottom_mid)) / noise)
    start, stop = _walls_extent(image, top, bot)
    return ChannelBand(top_mid, bottom_mid, rows, True, tilt, strength, start, stop)


def _walls_extent(image: np.ndarray, top: _Wall, bot: _Wall, reach: int = 6) -> tuple[float, float]:
    """The first and last column where both walls show, to a pixel: per column, each wall's
    grey-level range within ``reach`` rows of its line (smoothed over 5 columns) over its
    median where the blocks found the wall, the smaller of the two; the run above ½ around the
    blocks' middle (an inlet port or a reservoir, where the walls are not, ends it), each end
    then placed halfway between the levels on its two sides (the wall's contrast varies)."""
    h, w = image.shape
    cols = np.arange(w)
    shown = np.full(w, np.inf)
    for wall in (top, bot):
        rows = np.clip(np.round(wall.a + wall.b * cols).astype(int)[None, :] + np.arange(-reach, reach + 1)[:, None], 0, h - 1)
        patch = uniform_filter1d(image[rows, cols[None, :]].astype(np.float64), 5, axis=1)
        spread = patch.max(axis=0) - patch.min(axis=0)
        found = (cols >= wall.start) & (cols <= wall.stop)
        shown = np.minimum(shown, spread / max(float(np.median(spread[found] if found.any() else spread)), 1e-9))
    lo, hi = max(top.start, bot.start), min(top.stop, bot.stop)
    middle = int(np.clip(round(0.5 * (lo + hi)), 0, w - 1))
    if shown[middle] <= 0.5:
        return lo, hi
    hidden = shown <= 0.5
    for a, b in _runs(hidden):
        if b - a < BRIDGED_PX and a > 0 and b < w:
            hidden[a:b] = False  # an electrode or a mark across the walls: they go on past it
    gaps = np.flatnonzero(hidden)
    before, after = gaps[gaps < middle], gaps[gaps > middle]
    start = _end(shown, int(before[-1]) + 1, +1) if before.size else 0.0
    stop = _end(shown, int(after[0]) - 1, -1) if after.size else float(w - 1)
    return start, stop


#: a stretch where the walls do not show that is narrower than this [px] is not their end
BRIDGED_PX = 20


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The [start, stop) of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _end(shown: np.ndarray, i: int, inward: int) -> float:
    """Where the wall run near column ``i`` ends on the side away from ``inward`` (the run
    continues towards it): the crossing, interpolated between columns, of the level halfway
    between the medians 3–10 columns on either side (the boundary of two columns at their mean)."""
    n = len(shown)
    steps = np.arange(3, 11)
    level = 0.5 * (np.median(shown[np.clip(i + inward * steps, 0, n - 1)]) +
                   np.median(shown[np.clip(i - inward * steps, 0, n - 1)]))
    while 0 <= i - inward < n and shown[i - inward] > level:
        i -= inward
    while 0 <= i + inward < n and shown[i] <= level:
        i += inward
    if not 0 <= i - inward < n:
        return float(i)
    outside, inside = shown[i - inward], shown[i]
    frac = (level - outside) / max(inside - outside, 1e-9)
    return float(i - inward + inward * np.clip(frac, 0.0, 1.0))


#: the tilts [°] at which :func:`wall_signal` looks for the walls: up to 8° either way in steps
#: of 2°, then in steps of 0.25° (a wall smeared by at most 0.13 px per 30 columns) within 1°
#: of the best
COARSE_TILTS, FINE_TILTS = np.arange(-8.0, 8.01, 2.0), np.arange(-1.0, 1.01, 0.25)


def wall_signal(image: np.ndarray, block: int = 40) -> np.ndarray:
    """Per row of the image's middle column, the edge signal of lines along the walls: the
    row profile's gradient, smoothed so that both flanks of a thin wall line merge into one
    peak, of the image averaged along the tilt (:data:`COARSE_TILTS`, then :data:`FINE_TILTS`)
    at which the signal is strongest. A wall tilted by θ smears over w tan θ rows of the plain row profile (70 rows
    at 5° across 800 px), far beyond its own width: averaged along its own slope it stays
    sharp. Straight rows (the plain profile) win unless a slope is stronger."""
    h, w = image.shape

    def signal(profiles):
        return gaussian_filter1d(np.abs(np.gradient(gaussian_filter1d(profiles, 1.0, axis=-1), axis=-1)), 2.0, axis=-1)

    plain = signal(image.astype(np.float64).mean(axis=1))
    starts = np.arange(0, max(w - block, 0) + 1, block)
    if len(starts) < 3 or h < 2:
        return plain
    offsets = starts + 0.5 * (min(block, w) - 1) - 0.5 * (w - 1)
    blocks = np.stack([image[:, s:s + block].astype(np.float64).mean(axis=1) for s in starts])  # blocks × rows

    def along(tilts):  # the signals of the image averaged along each tilt, tilts × rows
        at = np.clip(np.arange(h)[None, None, :] + (np.tan(np.radians(tilts))[:, None] * offsets[None, :])[:, :, None],
                     0, h - 1)
        lo = np.minimum(at.astype(int), h - 2)
        frac = at - lo
        picked = np.take_along_axis(blocks[None], lo, axis=2) * (1 - frac) + np.take_along_axis(blocks[None], lo + 1, axis=2) * frac
        return signal(picked.mean(axis=1))

    coarse = along(COARSE_TILTS)
    tilts = COARSE_TILTS[int(np.argmax(coarse.max(axis=1)))] + FINE_TILTS
    fine = along(tilts)
    best = fine[int(np.argmax(fine.max(axis=1)))]
    return best if best.max() > plain.max() else plain


@dataclass(frozen=True)
class _Wall:
    """A wall's line row = a + b·column, and the first and last column where it is present."""

    a: float
    b: float
    start: float
    stop: float


def _follow_wall(image: np.ndarray, start_row: int, block: int = 40) -> _Wall:
    """The line through a wall, followed block by block from the middle of the image
    outwards (each block refined near its neighbour's row), fitted through the blocks
    where the wall stands out: at least a third of its median contrast."""
    w = image.shape[1]
    starts = np.arange(0, max(w - block, 0) + 1, block)
    centres = starts + 0.5 * (min(block, w) - 1)
    profiles = [image[:, s:s + block].astype(np.float64).mean(axis=1) for s in starts]
    mid = len(starts) // 2
    rows, contrast = np.empty(len(starts)), np.empty(len(starts))
    rows[mid], contrast[mid], _ = refine_wall(profiles[mid], start_row, reach=25)
    for order in (range(mid + 1, len(starts)), range(mid - 1, -1, -1)):
        prev = mid
        for k in order:
            rows[k], contrast[k], _ = refine_wall(profiles[k], int(round(rows[prev])))
            if contrast[k] >= contrast[mid] / 3:  # where the wall is gone, keep looking near its last row
                prev = k
    present = contrast >= np.median(contrast) / 3
    if present.sum() < 2:
        return _Wall(float(rows[mid]), 0.0, float(centres[0]), float(centres[-1]))
    b, a = np.polyfit(centres[present], rows[present], 1)
    inside = np.flatnonzero(present)
    return _Wall(float(a), float(b), float(centres[inside[0]]), float(centres[inside[-1]]))


def refine_wall(profile: np.ndarray, i: int, reach: int = 10) -> tuple[float, float, float]:
    """Sub-pixel wall row near ``i``, the wall's contrast there (grey levels), and the
    width s₂ [px] of its line where the wall shows as a line more than as a step (0 else).

    Fits a step with a line on it, a + b Φ((y − c)/s) + d exp(−(y − c)²/(2 s₂²)), sharing
    the centre c: a pure step (d = 0), a pure dark or bright line (b = 0) and a wall line
    between two different grey levels all give an unbiased c. The contrast is |b| + |d|.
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
        return float(i), 0.0, 0.0
    c = float(p[2])
    line = abs(p[1]) < abs(p[4])
    width = abs(p[5]) if line else abs(p[3])  # of the line, or of the step
    if not (lo <= c <= hi and 0.2 < width < reach):
        return float(i), 0.0, 0.0
    return c, float(abs(p[1]) + abs(p[4])), width if line else 0.0
