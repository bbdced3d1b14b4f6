"""The front tracker's sub-pixel leading edge, on the full-resolution band's difference to
the dry channel (:mod:`frontrheo.edges`): each row's edge by the area under its normalised
step, rows averaged in groups where the front is faint against the noise, a robust parabola
through the rows' edges, the leading edge at its maximum, with a standard error. The step
from dry channel to liquid is measured per row just behind the meniscus."""
from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter

from .calibration import ChannelBand
from .dry_channel import DryChannel
from .edges import parabola_tip, row_edges
from .robust import median
from .track_result import Overlay
from .tracker_settings import TrackerSettings

#: the liquid's contrast behind the front is remeasured every this many frames once known
CONTRAST_EVERY = 4


class FrontRefinement:
    """Refines the coarse front of a band ``band`` in images ``w`` px long, against the
    background of ``dry``; keeps the liquid's per-row ``contrast``, the rows averaged per
    edge (``group``) and the :class:`~frontrheo.track_result.Overlay` of the frame whose
    front is nearest the middle of the view."""

    def __init__(self, s: TrackerSettings, band: ChannelBand, w: int, dry: DryChannel):
        self.s, self.band, self.w, self.dry = s, band, w, dry
        self.sub_h = band.rows.stop - band.rows.start
        self.meniscus_px = max(s.meniscus_px, self.sub_h // 2)  # a deep meniscus trails further
        self.contrast = self.step_contrast = None
        self.contrast_frames = 0
        self.group = 1
        self.overlay: Overlay | None = None

    def tip(self, sub: np.ndarray, coarse_u: float, k: int, image: np.ndarray, direction: str,
            inlet_px: float | None):
        """Sub-pixel leading edge and its standard error (oriented full-res u) near
        ``coarse_u`` in frame ``k`` (``sub``: its band), or None while the liquid's grey
        level cannot be measured yet or too few rows show an edge."""
        reach = self.s.edge_reach_px
        bg = self.dry.full
        if direction == "right-to-left":
            sub, bg = sub[:, ::-1], bg[:, ::-1]
        contrast = self._contrast(sub, bg, coarse_u, inlet_px)
        lo = int(max(coarse_u - self.meniscus_px, 0))
        hi = int(min(coarse_u + self.s.downscale + reach + 2, self.w))
        if contrast is None or hi - lo < 2 * reach + 2:
            return None
        rows, edges = row_edges(sub[:, lo:hi].astype(np.float32) - bg[:, lo:hi], contrast, reach, self.group)
        edges += lo
        tip, err, used = parabola_tip(rows, edges, untilted=not self.band.found)
        if not np.isfinite(tip):
            return None
        self._keep_overlay(k, image, rows[used], edges[used], tip, direction)
        return tip, err

    def _contrast(self, sub, bg, coarse_u: float, inlet_px: float | None) -> np.ndarray | None:
        """Per-row grey-level step from dry channel to liquid, measured just behind the
        meniscus, smoothed across rows (vignetting varies slowly) and over frames; None
        until it can be measured (``inlet_px``: where the liquid starts; a region wet from the
        start shows no step). Sets the row grouping for a faint front."""
        self.contrast_frames += 1
        if (self.step_contrast is not None and self.group == 1 and self.contrast_frames > 8
                and self.contrast_frames % CONTRAST_EVERY):
            return self.step_contrast  # a clear front's step changes slowly; a faint one's needs every frame
        start = int(max(inlet_px or 0.0, 0.0))  # where the liquid starts (oriented)
        hi = int(coarse_u) - 2 * self.s.edge_reach_px - 8
        unusable = self.step_contrast is None  # none yet, or too faint to use
        if hi < start + 10 and unusable:
            hi = int(coarse_u) - 6  # the front has just entered: use the thin wet strip
        if hi >= start + 4:
            lo = max(hi - 10, start)
            c = median(sub[:, lo:hi].astype(np.float32) - bg[:, lo:hi], axis=1)
            c = median_filter(c, size=15, mode="nearest")
            self.contrast = c if unusable else 0.7 * self.contrast + 0.3 * c
        level = None if self.contrast is None else float(median(np.abs(self.contrast)))
        if level is None or level < 2.0:
            self.step_contrast = None
            return None
        # a row's edge needs the step ≳ 4 noise σ; average g rows to get there (g ≤ band / 10)
        self.group = int(np.clip(np.ceil((4.0 * self.dry.noise / level) ** 2), 1, max(self.sub_h // 10, 1)))
        sign = np.sign(median(self.contrast))
        self.step_contrast = sign * np.maximum(np.abs(self.contrast), 1.0)[:, None]
        return self.step_contrast

    def _keep_overlay(self, k, image, rows, edges, tip, direction: str):
        """Keep the frame whose front is nearest the middle of the view."""
        if self.overlay is not None and abs(self.overlay.tip_u - 0.5 * self.w) <= abs(tip - 0.5 * self.w):
            return
        to_image = (lambda u: self.w - 1 - u) if direction == "right-to-left" else (lambda u: u)
        self.overlay = Overlay(k, image.copy(), rows + self.band.rows.start, to_image(edges), float(to_image(tip)))
