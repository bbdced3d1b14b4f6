"""Where the channel begins in the front tracker's view, and where its liquid begins: given,
or where the walls begin, or the edge of a region wet from the start — first guessed, then
measured on the liquid that has entered, as px from the image's inlet-side edge along the flow."""
from __future__ import annotations

import numpy as np

from .calibration import ChannelBand
from .tracker_settings import TrackerSettings

#: the inlet's source where it is the edge of a region wet from the first frame (no walls, none given)
WET_EDGE = "edge of the region wet from the start"

#: the first blob's inlet is measured once the front has moved this far past it (full-res px)
ESTABLISHED_PX = 40


class InletPosition:
    """The inlet of a recording ``w`` px long with the channel ``band``: ``px`` (None: the
    image's edge) and ``source``, how it was found, and where the liquid's first blob begins
    (``liquid_px``), which differs from the inlet where a front is already in the channel at the
    start.

    The inlet is the one given; else where the walls begin inside the view (an inlet port or a
    reservoir there); else, where walls run from the image's edge or the inlet is said to lie
    beyond it, that edge, whatever was wet in the first frame (a front already some way in);
    else, without walls, the edge of a region wet from the start (measured where the liquid
    first leaves it).
    """

    def __init__(self, s: TrackerSettings, band: ChannelBand, w: int):
        self.s, self.band, self.w = s, band, w
        self.px, self.source = s.inlet_px, "given" if s.inlet_px is not None else None
        self.liquid_px = None
        self.first_blob = None  # the first front blob, whose trailing end is where the liquid begins
        self.first_blob_trail = 0.0

    def guess(self, direction: str) -> float | None:
        """Where the liquid is expected to start (oriented full-res u), before it is seen: the
        furthest of the inlet given, the walls' beginning and the edge of a region wet from the start."""
        wet = self.s.wet_until
        starts = [self.px - 0.5 if self.source == "given" else None, self._walls_begin(direction),
                  None if wet is None else (wet if direction == "left-to-right" else self.w - 1 - wet)]
        starts = [u for u in starts if u is not None]
        return max(starts) if starts else None

    def _walls_begin(self, direction: str) -> float | None:
        """Where the walls begin inside the view (oriented u), or None."""
        b = self.band
        start = b.start if direction == "left-to-right" else self.w - 1 - b.stop
        return start if b.found and start > 0.05 * self.w else None

    def awaits_first_blob(self, direction: str) -> bool:
        """Whether the first front blob is to say where the liquid begins: it is expected
        somewhere other than the image's edge."""
        return self.guess(direction) is not None

    def at_first_blob(self, blob: np.ndarray, trail: float, direction: str) -> None:
        """The first front blob (mask of the binned band, oriented as the image) and its
        trailing end (small oriented px): where the liquid begins, first estimated, refined by
        :meth:`settle` once the liquid behind it is well established."""
        self.first_blob, self.first_blob_trail = blob, trail
        self.liquid_px = trail * self.s.downscale
        self.place(direction)

    def place(self, direction: str) -> None:
        """Set the inlet once the flow's direction is known (see the class)."""
        if self.source is not None:
            return
        walls = self._walls_begin(direction)
        if walls is not None:
            self.px, self.source = walls + 0.5, "walls begin"
        elif self.band.found or self.s.wet_until is None or self.s.inlet_beyond_edge:
            self.source = "image edge"
        else:
            wet = self.s.wet_until if direction == "left-to-right" else self.w - 1 - self.s.wet_until
            self.px = self.liquid_px if self.liquid_px is not None else wet + 0.5
            self.source = WET_EDGE

    def liquid_from(self, direction: str) -> float | None:
        """Where the liquid begins (px from the inlet-side edge): measured, else guessed."""
        if self.liquid_px is not None:
            return self.liquid_px
        guess = self.guess(direction)
        return None if guess is None else guess + 0.5

    def settle(self, lead_s: float, sub: np.ndarray, bg: np.ndarray, direction: str) -> None:
        """Place the inlet (:meth:`place`), and measure where the liquid begins on the
        full-resolution band ``sub`` against the background ``bg`` once the front (``lead_s``,
        small oriented px) is well past the first blob."""
        self.place(direction)
        if self.first_blob is not None and (lead_s - self.first_blob_trail) * self.s.downscale > ESTABLISHED_PX:
            self._measure(self.first_blob, sub, bg, direction)
            self.first_blob = None
            if self.source == WET_EDGE:
                self.px = self.liquid_px

    def _measure(self, blob: np.ndarray, sub: np.ndarray, bg: np.ndarray, direction: str) -> None:
        """Where the liquid first leaves the region wet from the start (or the port), px
        from the image's inlet-side edge: near the trailing end of the first blob, the
        crossing of half the liquid's step in the band's mean full-resolution change."""
        if direction == "right-to-left":
            blob, sub, bg = blob[:, ::-1], sub[:, ::-1], bg[:, ::-1]
        rows = blob.any(axis=1)
        coarse = float(np.median(np.argmax(blob[rows], axis=1))) * self.s.downscale
        self.liquid_px = coarse
        profile = self.s.sign * (sub.astype(np.float32) - bg).mean(axis=0)
        lo, hi = int(max(coarse - 10, 0)), int(min(coarse + 30, self.w))
        p = profile[lo:hi]
        level = float(np.median(profile[int(min(coarse + 10, self.w - 1)):hi])) if hi > coarse + 11 else 0.0
        above = np.flatnonzero(p > 0.5 * level) if level > 0 else np.array([], int)
        if above.size and 0 < above[0] < p.size:
            i = int(above[0])
            frac = (0.5 * level - p[i - 1]) / max(p[i] - p[i - 1], 1e-6)
            self.liquid_px = lo + i - 1 + float(np.clip(frac, 0.0, 1.0)) + 0.5  # the crossing, from the edge
