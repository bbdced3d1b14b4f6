"""A first look at a recording, before tracking: how to view it and where the liquid is.

From a few frames (the warm-up at the start, and some spread over the recording, read by
seeking), :func:`survey` decides what a person would on a first look:

* a colour recording is read in its channel of most contrast between liquid and dry
  channel (turned to keep the liquid's grey sign);
* the flow axis: the orientation of the channel's walls where they are found (the
  stronger of the horizontal and the vertical pair), else the axis along which the
  changed (wetted) region grows;
* the tilt, from the walls, rotated away (:class:`~frontrheo.view.View`);
* the channel band between the walls in the levelled image (the whole image, or ROI,
  without walls); lines along the channel with the liquid on both sides (electrodes) are
  not its walls, and the walls are sought again past them;
* the direction: the end at which the changed region is anchored;
* where the liquid starts: the walls' beginning (an inlet port or reservoir in view) or
  the edge of a region wet from the first frame.

The warm-up background is each pixel's mean over the frames in which it is still dry
(:mod:`frontrheo.warmup`). Changes are measured against it after dividing out the illumination
(:mod:`frontrheo.illumination`), with the liquid's sign (``liquid``: "darker" or
"brighter" than the dry channel).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from .calibration import ChannelBand, find_channel, wall_signal
from .illumination import GainPlane
from .view import View
from .warmup import dry_mean, wetted

#: frames spread over the recording (after the warm-up) that the survey looks at
SAMPLES = 12
#: a channel whose walls drift by more than this across the image is rotated level
LEVEL_PX = 0.5
#: the fewest rows beside the channel's walls searched for another channel's
MIN_ROWS = 16
#: a change of the other sign than the liquid's taken for a sign of the wrong --liquid: its band mean
#: this many times the liquid sign's (on the project's and a reviewer's renders 3.2–63 where the liquid
#: was given the wrong sign, 0.02–0.6 where right) and at least this many grey levels
OTHER_SIGN_RATIO = 2.5
OTHER_SIGN_MIN = 3.0


@dataclass
class Survey:
    """What :func:`survey` found; positions u in the tracker's image (px)."""

    view: View
    band: ChannelBand
    background: np.ndarray  # the warm-up mean in the tracker's image (float32)
    first_raw: np.ndarray  # the first frame as recorded
    direction: str | None  # "left-to-right" / "right-to-left" in the tracker's image, None: not seen
    wet_until: float | None  # u where a region wet from the start ends (the inlet side), None: none
    samples: list[tuple[int, np.ndarray]] = field(default_factory=list, repr=False)  # (index, tracker image)
    axis_source: str = ""
    notes: list[str] = field(default_factory=list)
    other_channels: list[tuple[int, int]] = field(default_factory=list)  # wall pairs beside the band's (rows)
    not_walls: tuple[float, ...] = ()  # rows of lines along the channel the liquid covers on both sides
    other_sign_grows: bool = False  # a change of the other sign than the liquid's grows far more

    def sign_hint(self, liquid: str) -> str | None:
        """What to tell a user whose liquid may have the other sign than ``liquid``, or None."""
        if not self.other_sign_grows:
            return None
        other = "brighter" if liquid == "darker" else "darker"
        return (f"a region {other} than the dry channel grows over the recording, far more than any {liquid} "
                f"one: if that is the liquid, pass --liquid {other}")

    def lines_not_walls(self) -> str | None:
        """What to tell a user whose channel holds lines along it that were not taken for walls."""
        if not self.not_walls:
            return None
        across = "columns" if self.view.axis == "vertical" else "rows"
        rows = ", ".join(f"{r:.0f}" for r in sorted(self.not_walls))
        return f"lines along the channel at {across} {rows} have the liquid on both sides: not taken for its walls"

    def several_channels(self) -> str | None:
        """What to tell a user whose view holds other channels than the band's, or None."""
        if not self.other_channels:
            return None
        across = "columns" if self.view.axis == "vertical" else "rows"
        bands = [(self.band.rows.start, self.band.rows.stop)] + self.other_channels
        listed = ", ".join(f"{a}–{b - 1}" for a, b in sorted(bands))
        return (f"several channels in view (bands between wall pairs at {across} {listed}; the one at "
                f"{self.band.rows.start}–{self.band.rows.stop - 1} analysed): pass --roi x,y,w,h to choose a channel")


def survey(source, warmup: int, liquid: str = "darker", direction: str = "auto",
           roi: tuple[int, int, int, int] | None = None) -> Survey:
    """Look at ``source`` (a :class:`~frontrheo.video.FrameSource`) as described above.

    ``direction`` may fix the axis (``up``/``down``: vertical, ``left-to-right``/
    ``right-to-left``: horizontal). ``roi`` (x, y, w, h) restricts everything to that part.
    """
    n = source.n_frames
    late = np.unique(np.linspace(warmup, max(n - 1, warmup), SAMPLES).astype(int)) if n > warmup else \
        np.arange(warmup, warmup + 50, 5)
    frames = source.read_at(list(range(warmup)) + [int(i) for i in late], colour=source.colour)
    if len(frames) < warmup:
        frames = list(_first(source, warmup + 50, source.colour))
        late = np.arange(warmup, len(frames))
    raw_shape = frames[0].shape[:2]
    _check_roi(roi, raw_shape)
    base = View(raw_shape, roi)
    warm, later = frames[:warmup], list(zip(late, frames[warmup:]))
    sign = -1.0 if liquid == "darker" else 1.0
    channel, invert = (None, False) if frames[0].ndim == 2 else _colour_channel(base, warm, later, sign)
    view = View(raw_shape, roi, channel, invert)
    axis, axis_source = _axis(view, warm, later, sign, direction)
    view, bg, band = _levelled(View(raw_shape, roi, channel, invert, axis), warm, sign)
    samples = [(int(i), view(f)) for i, f in later]
    not_walls: tuple[float, ...] = ()
    for _ in range(2):  # lines the liquid lies beyond as well are not the channel's walls
        crossed = _crossed_walls(bg, band, samples, sign)
        if not crossed:
            break
        not_walls += crossed
        view, bg, band = _levelled(view, warm, sign, not_walls)
        samples = [(int(i), view(f)) for i, f in later]
    deltas = changes(bg, [s for _, s in samples], sign)
    direction_found, wet_until = _anchor(bg, band, deltas)
    if direction in ("left-to-right", "right-to-left"):
        direction_found = direction
    elif direction in ("up", "down"):  # the quarter turn clockwise takes "up" to left-to-right
        direction_found = "left-to-right" if direction == "up" else "right-to-left"
    return Survey(view, band, bg, frames[0], direction_found, wet_until, samples, axis_source,
                  other_channels=_other_channels(bg, band), not_walls=not_walls,
                  other_sign_grows=_other_sign_grows(band, deltas))


def _levelled(view: View, warm, sign: float, not_walls: tuple[float, ...] = ()) -> tuple[View, np.ndarray, ChannelBand]:
    """The view rotated level along the channel's walls, its warm-up background and band."""
    bg = _dry_background([view(f) for f in warm], sign)
    band = find_channel(bg, not_walls=not_walls)
    for _ in range(3):  # level, and measure again: a steep wall is first read a little short
        if not (band.found and abs(np.tan(np.radians(band.tilt_deg))) * bg.shape[1] > LEVEL_PX):
            break
        view = replace(view, tilt_deg=view.tilt_deg + band.tilt_deg)
        bg = _dry_background([view(f) for f in warm], sign)
        band = find_channel(bg, not_walls=not_walls)
    return view, bg, band


def _crossed_walls(bg: np.ndarray, band: ChannelBand, samples, sign: float) -> tuple[float, ...]:
    """The band's walls (rows) that the liquid, in the latest sample, lies beyond as well as
    within: measured where it has wetted the band, its change just outside a wall (3 px and
    up to 0.3 of the band's width beyond it) against the change inside."""
    if not (band.found and samples):
        return ()
    change = changes(bg, [samples[-1][1]], sign)[0]
    rows = band.rows
    inside = cv2.blur(change[rows], (5, 1)).mean(axis=0)
    cols = np.flatnonzero(_wet(inside, _band_noise(bg, rows)))
    cols = cols[(cols >= band.start + 5) & (cols <= band.stop - 5)]
    if cols.size < 10:
        return ()
    per_row = np.median(change[:, cols], axis=1)
    level = float(np.median(per_row[rows]))
    reach = max(6, int(0.3 * (band.bottom - band.top)))
    out = []
    for wall, outward in ((band.top, -1), (band.bottom, 1)):
        a, b = sorted((int(round(wall)) + 3 * outward, int(round(wall)) + (3 + reach) * outward))
        beyond = per_row[max(a, 0):max(min(b, len(per_row)), 0)]
        if beyond.size >= 4 and np.median(beyond) > 0.5 * level:
            out.append(float(wall))
    return tuple(out)


def _band_noise(bg: np.ndarray, rows: slice) -> float:
    """The noise of a column mean over the band's rows (grey levels), from the background."""
    return 1.4826 * float(np.median(np.abs(np.diff(bg[rows], axis=1)))) / np.sqrt(2 * (rows.stop - rows.start)) + 0.05


def _wet(profile: np.ndarray, noise: float) -> np.ndarray:
    """The columns of a change profile along the band that the liquid covers."""
    return profile > max(0.5 * profile.max(), 6.0 * noise)


def _other_channels(bg: np.ndarray, band: ChannelBand) -> list[tuple[int, int]]:
    """The bands (rows) of wall pairs found beside ``band``'s walls, above and below them, at
    least half as strong: a chip with several channels in view."""
    if not band.found:
        return []
    signal = wall_signal(bg)
    weaker = min(signal[int(np.clip(round(r), 0, len(signal) - 1))] for r in (band.top, band.bottom))
    out = []
    for lo, hi in ((0, int(band.top) - 2), (int(np.ceil(band.bottom)) + 3, bg.shape[0])):
        strip = np.ascontiguousarray(bg[lo:hi])
        if hi - lo < MIN_ROWS or wall_signal(strip).max() < 0.5 * weaker:
            continue  # nothing there as strong as half the weaker wall: no walls to follow
        other = find_channel(strip)
        if other.found and other.strength >= 0.5 * band.strength:
            out.append((other.rows.start + lo, other.rows.stop + lo))
    return out


def _first(source, count: int, colour: bool):
    for k, f in enumerate(source.frames(colour)):
        if k >= count:
            return
        yield f


def _check_roi(roi, shape) -> None:
    from .errors import SetupError

    if roi is None:
        return
    x, y, w, h = roi
    if x + w > shape[1] or y + h > shape[0]:
        raise SetupError(f"roi {x},{y},{w},{h} reaches beyond the {shape[1]}×{shape[0]} px frame")


def changes(bg: np.ndarray, frames: list[np.ndarray], sign: float) -> list[np.ndarray]:
    """Each frame's change against the background with the liquid's sign (grey levels),
    the illumination divided out (a plane fitted robustly, past the changed blocks)."""
    gain = GainPlane(bg.shape)
    ref = gain.blocks(bg)
    out = []
    for f in frames:
        img = f.astype(np.float32)
        gain.fit(gain.blocks(img), ref, np.ones_like(ref, bool))
        out.append(sign * (img / gain.field() - bg))
    return out


def _dry_background(images: list[np.ndarray], sign: float) -> np.ndarray:
    """The warm-up's mean over each pixel's dry frames (:mod:`frontrheo.warmup`: a front
    moving in the warm-up is not smeared into it)."""
    images = [np.asarray(i, np.float32) for i in images]
    first, last = changes(images[0], [images[0], images[-1]], sign)
    if not wetted([first, last])[-1].any():  # nothing wet by the last: filling only adds liquid
        return np.mean(images, axis=0, dtype=np.float64).astype(np.float32)
    return dry_mean(images, wetted(changes(images[0], images, sign)))


def _colour_channel(view: View, warm, later, sign: float) -> tuple[int | None, bool]:
    """The BGR channel in which the liquid differs most from the dry channel, and whether to
    invert it so that the liquid keeps its grey sign; (None, False) to read luma."""
    bg = np.mean([_crop(view, f) for f in warm], axis=0).astype(np.float32)
    last = _crop(view, later[-1][1]).astype(np.float32) if later else bg
    diff = last - bg  # H × W × 3
    grey = diff @ np.array([0.114, 0.587, 0.299], np.float32)
    changed = np.abs(diff).max(axis=2)
    mask = changed > max(5.0 * np.median(changed), 4.0)
    if mask.sum() < 0.002 * mask.size:
        return None, False
    steps = np.median(diff[mask], axis=0)
    luma = float(np.median(grey[mask]))
    best = int(np.argmax(np.abs(steps)))
    if abs(steps[best]) < 1.5 * abs(luma):
        return None, False
    reference = luma if abs(luma) > 2.0 else -sign * abs(steps[best])  # keep the grey sign
    return best, bool(np.sign(steps[best]) != np.sign(reference))


def _crop(view: View, frame: np.ndarray) -> np.ndarray:
    if view.roi is None:
        return frame
    x, y, w, h = view.roi
    return frame[y:y + h, x:x + w]


def _axis(view: View, warm, later, sign: float, direction: str) -> tuple[str, str]:
    """The flow axis and how it was decided."""
    if direction in ("up", "down"):
        return "vertical", "given direction"
    if direction in ("left-to-right", "right-to-left"):
        return "horizontal", "given direction"
    bg = _dry_background([view.grey(f) for f in warm], sign)
    across = {"horizontal": find_channel(bg), "vertical": find_channel(np.ascontiguousarray(bg.T))}
    found = {a: b for a, b in across.items() if b.found}
    if found:
        axis = max(found, key=lambda a: found[a].strength)
        return axis, "channel walls"
    deltas = changes(bg, [view.grey(f) for _, f in later], sign)
    best_h = best_v = 0.0
    for d in deltas:
        best_h = max(best_h, float(np.std(cv2.blur(d, (5, 5)).mean(axis=0))))  # varies along columns
        best_v = max(best_v, float(np.std(cv2.blur(d, (5, 5)).mean(axis=1))))  # varies along rows
    return ("vertical" if best_v > best_h else "horizontal"), "growth of the wetted region"


def _other_sign_grows(band: ChannelBand, deltas: list[np.ndarray]) -> bool:
    """Whether a change of the other sign than the liquid's grows in the band far more than
    the liquid's sign does (its mean over the band, the largest of the samples): the liquid
    taken with the wrong sign (``--liquid``)."""
    if not deltas:
        return False
    own = max(float(np.mean(np.clip(d[band.rows], 0, None))) for d in deltas)
    other = max(float(np.mean(np.clip(-d[band.rows], 0, None))) for d in deltas)
    return other > OTHER_SIGN_RATIO * own and other > OTHER_SIGN_MIN


def _anchor(bg: np.ndarray, band: ChannelBand, deltas: list[np.ndarray]) -> tuple[str | None, float | None]:
    """The direction from the end the changed region is anchored at, and where a region
    wet from the start ends (None when the liquid starts at the frame's edge or the walls'
    beginning)."""
    rows = band.rows
    w = bg.shape[1]
    profiles = [cv2.blur(d[rows], (5, 1)).mean(axis=0) for d in deltas]
    noise = _band_noise(bg, rows)
    for p in profiles:
        wet = _wet(p, noise)
        share = wet.mean()
        if p.max() < 6.0 * noise or not 0.05 <= share <= 0.9:
            continue
        idx = np.flatnonzero(wet)
        lo, hi = int(idx[0]), int(idx[-1])
        left_gap, right_gap = lo - band.start, band.stop - hi
        if min(left_gap, right_gap) > 0.25 * w:
            continue  # a blob in the middle: not a front
        direction = "left-to-right" if left_gap <= right_gap else "right-to-left"
        gap = left_gap if direction == "left-to-right" else right_gap
        wet_until = None
        if gap > 3:
            wet_until = float(lo if direction == "left-to-right" else hi)
        return direction, wet_until
    return None, None
