"""Front tracking: MOG2 background subtraction, the liquid's contour, its leading edge.

The method of thesis §6.3 — MOG2 background subtraction, external contours, the largest
one's maximum x — made robust:

* work only in the channel band between the walls (:mod:`frontrheo.calibration`), and on
  a copy binned by ``downscale`` for the coarse search;
* shadows off; the model learns during ``warmup`` frames of the dry channel, which yield
  no front, and is frozen afterwards, so a slow or pinned front is never absorbed;
* lamp flicker is divided out with the grey level outside the channel;
* the front is the foreground blob that spans the channel's width and is joined to the
  inlet side of the view (continuity gating: it must overlap the wetted region of the
  previous frame and lie within a velocity gate), so dust, bubbles and noise cannot
  capture it; the binned band is smoothed (3×3) before MOG2 so that faint fronts clear its
  threshold, and MOG2's variances start at the noise measured over the warm-up;
* sub-pixel refinement on the full-resolution difference to the warm-up background:
  each row's edge by the area under its normalised step (unbiased for any symmetric
  blur), a robust parabola through the rows' edges, the leading edge at its maximum,
  with a standard error from the fit;
* the trace ends when the front leaves the view or is lost.

Image coordinate u has pixel centres at integers; positions are returned as the
distance in px from the frame's inlet-side edge (u = −½), along the flow.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Callable, Iterable

import cv2
import numpy as np
from scipy.ndimage import median_filter

from .calibration import ChannelBand, find_channel
from .errors import TrackingError

log = logging.getLogger(__name__)

DIRECTIONS = ("auto", "left-to-right", "right-to-left")


@dataclass(frozen=True)
class TrackerSettings:
    """Tuning of :func:`track_front`; the defaults suit 8-bit recordings of 100–300 px
    across the channel."""

    warmup: int = 10  # frames of dry channel that train the background model
    history: int = 200  # MOG2 history during warm-up
    var_threshold: float = 25.0  # MOG2 squared Mahalanobis threshold
    downscale: int = 2  # binning of the band for the coarse search
    refine: bool = True  # sub-pixel refinement of the leading edge
    min_area: float = 0.004  # smallest front blob, as a fraction of the band's area
    direction: str = "auto"
    lost_frames: int = 10  # frames without a front after which the trace ends
    edge_reach_px: int = 6  # half-width of each row's sub-pixel window
    meniscus_px: int = 48  # how far a row's edge may trail the tip (at least half the band)

    def __post_init__(self):
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {DIRECTIONS}, got {self.direction!r}")
        if self.warmup < 1 or self.downscale < 1:
            raise ValueError("warmup and downscale must be at least 1")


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
    """Positions of the front, px from the frame's inlet-side edge, per tracked frame."""

    frame: np.ndarray
    x_px: np.ndarray
    x_err_px: np.ndarray
    direction: str
    band: ChannelBand
    frames_read: int
    end_reason: str
    width_px: int
    overlay: Overlay | None = field(default=None, repr=False)


def track_front(frames: Iterable[np.ndarray], settings: TrackerSettings = TrackerSettings(),
                band: ChannelBand | None = None,
                progress: Callable[[int], None] | None = None) -> TrackResult:
    """Track the liquid front through ``frames`` (2-D uint8 arrays).

    ``band`` defaults to :func:`~frontrheo.calibration.find_channel` on the first frame.
    ``progress`` is called with each frame index. Raises
    :class:`~frontrheo.errors.TrackingError` when no front enters the view, or when it
    never moves.
    """
    tracker: _Tracker | None = None
    k = -1
    for k, image in enumerate(frames):
        if tracker is None:
            tracker = _Tracker(image, settings, band or find_channel(image))
        if progress is not None:
            progress(k)
        if not tracker.step(k, image):
            break
    if tracker is None:
        raise TrackingError("the recording holds no frames")
    return tracker.result(k + 1)


class _Tracker:
    def __init__(self, first: np.ndarray, s: TrackerSettings, band: ChannelBand):
        self.s = s
        self.band = band
        self.h_img, self.w = first.shape
        rows = band.rows
        self.sub_h = rows.stop - rows.start
        ds = s.downscale
        self.small_size = (self.w // ds, self.sub_h // ds)
        self.mog = None  # built at the end of the warm-up, from its frames
        self.warm: list[np.ndarray] = []
        self.kernel = np.ones((5, 5), np.uint8)  # opens away specks the 3×3 smoothing spread
        self.ref_rows = self._reference_rows(band)
        self.ref_level = None
        self.bg_sum = np.zeros((self.sub_h, self.w), np.float64)
        self.bg = None
        self.min_area = s.min_area * self.small_size[0] * self.small_size[1]
        self.meniscus_px = max(s.meniscus_px, self.sub_h // 2)  # a deep meniscus trails further
        self.direction = None if s.direction == "auto" else s.direction
        self.frames: list[int] = []
        self.x: list[float] = []
        self.err: list[float] = []
        self.lead_s = None  # last coarse leading edge, small oriented px
        self.v_s = 0.0  # coarse velocity, small px per frame
        self.last_k = -1
        self.detections = 0  # frames in which the front blob was found
        self.contrast = None
        self.end_reason = "end of recording"
        self.overlay: Overlay | None = None

    def _reference_rows(self, band: ChannelBand):
        """Rows outside the channel (for the flicker gain), or None if there are none."""
        if not band.found:
            return None
        gap = 0.1 * band.width_px + 3
        above = np.arange(0, max(int(band.top - gap), 0))
        below = np.arange(min(int(band.bottom + gap) + 1, self.h_img), self.h_img)
        idx = np.concatenate([above, below])[::4]
        return idx if idx.size >= 2 else None

    def _normalised(self, image: np.ndarray) -> np.ndarray:
        sub = image[self.band.rows]
        if self.ref_rows is None:
            return sub
        level = float(image[self.ref_rows, ::8].mean())
        if self.ref_level is None:
            self.ref_level = level
        gain = self.ref_level / max(level, 1e-6)
        return sub if abs(gain - 1.0) < 2e-3 else cv2.convertScaleAbs(sub, alpha=gain)

    def step(self, k: int, image: np.ndarray) -> bool:
        """Process frame ``k``; False once the trace has ended."""
        if image.shape != (self.h_img, self.w):
            raise TrackingError(f"frame {k} has shape {image.shape}, the first had {(self.h_img, self.w)}")
        sub = self._normalised(image)
        small = cv2.resize(sub, self.small_size, interpolation=cv2.INTER_AREA) if self.s.downscale > 1 else sub
        small = cv2.blur(small, (3, 3))  # a third of the noise: faint fronts clear MOG2's threshold
        if k < self.s.warmup:
            self.warm.append(small)
            self.bg_sum += sub
            return True
        if self.mog is None:
            self.bg = (self.bg_sum / self.s.warmup).astype(np.float32)
            self.mog = self._trained_model()
        mask = self.mog.apply(small, learningRate=0)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self.kernel)
        lead_s = self._front_blob(mask, k)
        if lead_s is None:
            if self.lead_s is not None and k - self.last_k > self.s.lost_frames:
                self.end_reason = f"front lost after frame {self.last_k}"
                return False
            return True
        ds = self.s.downscale
        coarse_u = (lead_s + 0.5) * ds - 0.5
        if coarse_u >= self.w - 1 - (self.s.edge_reach_px + ds + 2):
            self.end_reason = f"front left the view at frame {k}"
            return False
        tip = self._refine(sub, coarse_u, k, image) if self.s.refine else (coarse_u, ds / np.sqrt(12.0))
        if self.lead_s is not None:
            self.v_s = 0.5 * self.v_s + 0.5 * (lead_s - self.lead_s) / (k - self.last_k)
        self.lead_s, self.last_k = lead_s, k
        self.detections += 1
        if tip is not None:  # None: not refinable yet (entering front): no position rather than a coarse one
            self.frames.append(k)
            self.x.append(tip[0] + 0.5)
            self.err.append(tip[1])
        return True

    def _trained_model(self):
        """MOG2 (shadows off) trained on the warm-up frames, its variances started at the
        sensor noise measured across them rather than OpenCV's fixed guess (σ ≈ 3.9 grey
        levels), which a short warm-up would keep and which hides faint fronts."""
        mog = cv2.createBackgroundSubtractorMOG2(history=self.s.history, varThreshold=self.s.var_threshold,
                                                 detectShadows=False)
        if len(self.warm) > 1:
            var = float(np.median(np.var(np.stack(self.warm).astype(np.float32), axis=0, ddof=1)))
            mog.setVarInit(max(var, 0.25))
            mog.setVarMin(max(0.5 * var, 0.1))
        for small in self.warm:
            mog.apply(small, learningRate=-1)
        self.warm = []
        return mog

    def _front_blob(self, mask: np.ndarray, k: int):
        """Leading edge (small oriented px) of the blob that is the liquid, or None."""
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return None
        ws = self.small_size[0]
        left, width, area = stats[1:, cv2.CC_STAT_LEFT], stats[1:, cv2.CC_STAT_WIDTH], stats[1:, cv2.CC_STAT_AREA]
        right = left + width - 1
        # the liquid fills the channel across its width; dust, bubbles and noise do not
        big = (area >= self.min_area) & (stats[1:, cv2.CC_STAT_HEIGHT] >= 0.5 * self.small_size[1])
        if self.direction is None:
            from_left = big & (left <= 1) & (right < ws - 2)
            from_right = big & (right >= ws - 2) & (left > 1)
            if not (from_left.any() or from_right.any()):
                return None
            best_left = area[from_left].max() if from_left.any() else 0
            best_right = area[from_right].max() if from_right.any() else 0
            self.direction = "left-to-right" if best_left >= best_right else "right-to-left"
            log.info("flow direction detected: %s", self.direction)
        trail = left if self.direction == "left-to-right" else ws - 1 - right
        candidates = np.flatnonzero(big & (trail <= (1 if self.lead_s is None else self.lead_s + 2)))
        if candidates.size == 0:
            return None
        lead = np.array([self._robust_lead(labels == i + 1) for i in candidates])
        if self.lead_s is not None and self.detections >= 3:
            dk = k - self.last_k
            predicted = self.lead_s + self.v_s * dk
            gate = 4.0 + 2.0 * abs(self.v_s) * dk
            inside = (lead >= self.lead_s - 3 - abs(self.v_s)) & (lead <= predicted + gate)
            candidates, lead = candidates[inside], lead[inside]
            if candidates.size == 0:
                return None
        return float(lead[np.argmax(area[candidates])])

    def _robust_lead(self, blob: np.ndarray) -> float:
        """Leading edge of a blob (small oriented px): the 90th percentile of its rows'
        leading ends, so that a speck of dust touching the front cannot drag it ahead."""
        if self.direction == "right-to-left":
            blob = blob[:, ::-1]
        rows = blob.any(axis=1)
        ends = blob.shape[1] - 1 - np.argmax(blob[rows, ::-1], axis=1)
        return float(np.percentile(ends, 90))

    def _refine(self, sub: np.ndarray, coarse_u: float, k: int, image: np.ndarray):
        """Sub-pixel leading edge and its standard error (oriented full-res u), or None while
        the liquid's grey level cannot be measured yet or too few rows show an edge."""
        s = self.s
        reach = s.edge_reach_px
        if self.direction == "right-to-left":
            sub, bg = sub[:, ::-1], self.bg[:, ::-1]
        else:
            bg = self.bg
        contrast = self._contrast(sub, bg, coarse_u)
        lo = int(max(coarse_u - self.meniscus_px, 0))
        hi = int(min(coarse_u + s.downscale + reach + 2, self.w))
        if contrast is None or hi - lo < 2 * reach + 2:
            return None
        diff = sub[:, lo:hi].astype(np.float32) - bg[:, lo:hi]
        wet = cv2.blur(diff / contrast, (3, 1)) > 0.5
        has = wet.any(axis=1)
        last = diff.shape[1] - 1 - np.argmax(wet[:, ::-1], axis=1)  # last wet column per row
        # the step's height right behind each row's own edge: shading varies along x
        behind = np.clip(last[:, None] + np.arange(-2 * reach - 4, -reach - 1), 0, diff.shape[1] - 1)
        local = median_filter(np.median(np.take_along_axis(diff, behind, axis=1), axis=1), size=15, mode="nearest")
        local = np.where(np.abs(local) > 0.5 * np.abs(contrast[:, 0]), local, contrast[:, 0])
        norm = np.clip(diff / local[:, None], 0.0, 1.0)
        start = np.clip(last - reach, 0, norm.shape[1] - 2 * reach - 1)
        cols = start[:, None] + np.arange(2 * reach + 1)
        # area under the normalised step = distance from the window's start to the edge
        edges = lo + start - 0.5 + np.take_along_axis(norm, cols, axis=1).sum(axis=1)
        rows = np.arange(self.sub_h, dtype=float)[has]
        tip, err, used = _parabola_tip(rows, edges[has])
        if not np.isfinite(tip):
            return None
        self._keep_overlay(k, image, rows[used], edges[has][used], tip)
        return tip, err

    def _contrast(self, sub, bg, coarse_u: float) -> np.ndarray | None:
        """Per-row grey-level step from dry channel to liquid, measured just behind the
        meniscus, smoothed across rows (vignetting varies slowly) and over frames; None
        until it can be measured."""
        hi = int(coarse_u) - 2 * self.s.edge_reach_px - 8
        if hi < 10 and self.contrast is None:
            hi = int(coarse_u) - 6  # the front has just entered: use the thin wet strip
        if hi >= 4:
            lo = max(hi - 10, 0)
            c = np.median(sub[:, lo:hi].astype(np.float32) - bg[:, lo:hi], axis=1)
            c = median_filter(c, size=15, mode="nearest")
            self.contrast = c if self.contrast is None else 0.7 * self.contrast + 0.3 * c
        if self.contrast is None or np.median(np.abs(self.contrast)) < 2.0:
            return None
        sign = np.sign(np.median(self.contrast))
        return sign * np.maximum(np.abs(self.contrast), 1.0)[:, None]

    def _keep_overlay(self, k, image, rows, edges, tip):
        """Keep the frame whose front is nearest the middle of the view."""
        if self.overlay is not None and abs(self.overlay.tip_u - 0.5 * self.w) <= abs(tip - 0.5 * self.w):
            return
        to_image = (lambda u: self.w - 1 - u) if self.direction == "right-to-left" else (lambda u: u)
        self.overlay = Overlay(k, image.copy(), rows + self.band.rows.start, to_image(edges), float(to_image(tip)))

    def result(self, frames_read: int) -> TrackResult:
        if not self.x:
            raise TrackingError("no front found in view (is the liquid entering after the "
                                f"first {self.s.warmup} warm-up frames, within the channel band?)")
        x = np.asarray(self.x)
        if np.ptp(x) < 3.0:
            raise TrackingError(f"the front never moves (stays within {np.ptp(x):.1f} px over {len(x)} frames)")
        return TrackResult(np.asarray(self.frames), x, _with_scatter(self.frames, x, np.asarray(self.err)),
                           self.direction, self.band, frames_read, self.end_reason, self.w, self.overlay)


def _with_scatter(frames, x: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Position errors no smaller than the trace's own frame-to-frame scatter.

    The fit's standard error assumes independent rows; blur and compression correlate
    them. The scatter is estimated from second differences of consecutive frames,
    σ = 1.4826 MAD(x[i+1] − 2x[i] + x[i−1]) / √6, which a smooth motion leaves at zero.
    """
    frames = np.asarray(frames)
    run = np.flatnonzero((np.diff(frames[:-1]) == 1) & (np.diff(frames[1:]) == 1))
    if run.size < 5:
        return err
    d2 = x[run + 2] - 2 * x[run + 1] + x[run]
    scatter = 1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0)
    return np.maximum(err, scatter)


def _parabola_tip(rows: np.ndarray, edges: np.ndarray, passes: int = 3):
    """Maximum of a robust parabola edge(row) over the rows, with its standard error.

    Least squares by the 3×3 normal equations, refitted without rows more than 3 MAD (at
    least 0.3 px) off, up to ``passes`` times. Returns (tip, stderr, mask of the rows used);
    (nan, nan, mask) with fewer than 8 rows.
    """
    used = np.ones(rows.size, bool)
    if rows.size < 8:
        return np.nan, np.nan, used
    y = rows - rows.mean()
    A = np.stack([y**2, y, np.ones_like(y)], axis=1)

    def fit(mask):
        normal = A[mask].T @ A[mask]
        return np.linalg.solve(normal, A[mask].T @ edges[mask]), normal

    coef, normal = fit(used)
    for _ in range(passes):
        res = edges - A @ coef
        mad = 1.4826 * np.median(np.abs(res[used]))
        new = np.abs(res) <= max(3.0 * mad, 0.3)
        if new.sum() < 8 or np.array_equal(new, used):
            break
        used = new
        coef, normal = fit(used)
    a, b, _ = coef
    y_lo, y_hi = y[used].min(), y[used].max()
    candidates = [y_lo, y_hi] + ([-b / (2 * a)] if a < 0 and y_lo < -b / (2 * a) < y_hi else [])
    y_tip = max(candidates, key=lambda yy: np.polyval(coef, yy))
    a_tip = np.array([y_tip**2, y_tip, 1.0])
    res = edges[used] - A[used] @ coef
    sigma2 = float(res @ res) / max(used.sum() - 3, 1)
    return float(a_tip @ coef), float(np.sqrt(sigma2 * (a_tip @ np.linalg.solve(normal, a_tip)))), used
