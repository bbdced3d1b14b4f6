"""The front tracker's per-frame detectors on the binned band, and the coarse front's motion.

* the liquid's blob: the foreground of the liquid's sign that spans the channel's width and
  is joined to the inlet, gated for continuity (it must overlap the wetted region of the
  previous frame and lie within a velocity gate), so dust, bubbles and noise cannot capture
  it; its leading edge is a high percentile of its rows' ends;
* the band profile's lead, for a front too faint for MOG2's per-pixel test: averaged over
  the band's rows, the noise drops by √rows;
* the receding watch: a region of the other sign growing from an end of the channel is the
  channel drying, not filling.

Both detectors bridge a gap along the flow no wider than ``BRIDGE_PX`` (:func:`bridged`): a
narrow band across the channel that the liquid does not change (an opaque electrode, a
scratch) does not cut the wetted region in two.

Positions are small oriented px: binned px from the inlet-side edge, along the flow.
"""
from __future__ import annotations

import logging
from typing import NamedTuple

import cv2
import numpy as np

from .inlet_position import InletPosition
from .tracker_settings import DIRECTIONS, TrackerSettings

log = logging.getLogger(__name__)


class Blobs(NamedTuple):
    """Connected components of a mask: their count (the background included), labels,
    columns of their ends, rows of their tops and bottoms, areas, and which of them are
    big enough to be the liquid."""

    count: int
    labels: np.ndarray
    left: np.ndarray
    right: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    area: np.ndarray
    big: np.ndarray

    def mask(self, i: int) -> tuple[np.ndarray, int]:
        """Blob ``i``'s mask within its bounding box, and the box's first column."""
        t, b, left = self.top[i], self.bottom[i], self.left[i]
        return self.labels[t:b + 1, left:self.right[i] + 1] == i + 1, int(left)


#: the widest gap along the flow (full-resolution px) that the detectors bridge
BRIDGE_PX = 10

#: up to this many components, :func:`components` measures each one itself
FEW_COMPONENTS = 16


def bridged(mask: np.ndarray, downscale: int) -> np.ndarray:
    """``mask`` (uint8, 0/255, rows × binned columns) with each row's gaps of up to
    ``BRIDGE_PX`` full-resolution px between set pixels filled (a closing along the flow)."""
    width = BRIDGE_PX // downscale + 1
    return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((1, width), np.uint8))


def components(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """``cv2.connectedComponentsWithStats(mask, connectivity=8)`` without its centroids: the
    count (the background included), the labels and each component's left, top, width,
    height and area (row 0, the background's, left unset). OpenCV's statistics cost ~5× its
    labelling on a binned band; for the few components a front's mask holds, a bounding
    rectangle and a pixel count per component are cheaper."""
    n, labels = cv2.connectedComponents(mask, connectivity=8)
    if n > FEW_COMPONENTS:
        return cv2.connectedComponentsWithStats(mask, connectivity=8)[:3]
    stats = np.zeros((n, 5), np.int32)
    for i in range(1, n):
        blob = (labels == i).view(np.uint8)
        stats[i, :4] = cv2.boundingRect(blob)
        stats[i, 4] = cv2.countNonZero(blob)
    return n, labels, stats


class CoarseFront:
    """The coarse front on the binned band of ``small_size`` (w, h): the flow direction,
    the last leading edge ``lead_s`` and its velocity ``v_s`` (small px per frame), the
    frame ``last_k`` it was seen in, and the counts of ``detections`` and of frames in
    which the channel looked ``receding``."""

    def __init__(self, s: TrackerSettings, small_size: tuple[int, int], inlet: InletPosition):
        self.s = s
        self.small_size = small_size
        self.inlet = inlet
        self.min_area = s.min_area * small_size[0] * small_size[1]
        self.direction = None if s.direction == "auto" else s.direction
        self.lead_s: float | None = None
        self.v_s = 0.0
        self.last_k = -1
        self.detections = 0
        self.receding = 0

    def advance(self, lead_s: float, k: int) -> None:
        """The front's leading edge in frame ``k``."""
        if self.lead_s is not None:
            self.v_s = 0.5 * self.v_s + 0.5 * (lead_s - self.lead_s) / (k - self.last_k)
        self.lead_s, self.last_k = lead_s, k
        self.detections += 1

    def ahead(self, u_small: np.ndarray, margin: float) -> np.ndarray:
        """Which binned columns ``u_small`` (image orientation) lie further ahead of the
        front than ``margin`` and twice a frame's travel: the channel still dry."""
        lead = self.lead_s + margin + 2 * abs(self.v_s)
        if self.direction == "right-to-left":
            return u_small < self.small_size[0] - 1 - lead
        return u_small > lead

    def in_gate(self, lead, k: int):
        """Whether a leading edge in frame ``k`` is continuous with the tracked front: no
        further back than the previous frame's, no further ahead than the velocity allows
        and a band of ``BRIDGE_PX`` (which may have hidden it, slowing its velocity) more
        (always, until the front has been seen 3 times)."""
        if self.lead_s is None or self.detections < 3:
            return np.ones_like(lead, bool)
        dk = k - self.last_k
        predicted = self.lead_s + self.v_s * dk
        gate = 4.0 + BRIDGE_PX / self.s.downscale + 2.0 * abs(self.v_s) * dk
        return (lead >= self.lead_s - 3 - abs(self.v_s)) & (lead <= predicted + gate)

    def blobs(self, mask: np.ndarray) -> Blobs:
        """The connected components of ``mask`` (8-connected), big ones marked."""
        n, labels, stats = components(mask)
        left, width, area = stats[1:, cv2.CC_STAT_LEFT], stats[1:, cv2.CC_STAT_WIDTH], stats[1:, cv2.CC_STAT_AREA]
        top, height = stats[1:, cv2.CC_STAT_TOP], stats[1:, cv2.CC_STAT_HEIGHT]
        # the liquid fills the channel across its width; dust, bubbles and noise do not
        big = (area >= self.min_area) & (height >= 0.5 * self.small_size[1])
        return Blobs(n, labels, left, left + width - 1, top, top + height - 1, area, big)

    def watch_receding(self, mask: np.ndarray, weight: int) -> None:
        """Count frames (``weight`` per frame looked at) in which a region of the other
        sign than the liquid's spans the channel from one end: the channel drying."""
        b = self.blobs(mask)
        ws = self.small_size[0]
        if b.count > 1 and (b.big & ((b.left <= 1) | (b.right >= ws - 2)) & (b.area >= 4 * self.min_area)).any():
            self.receding += weight

    def blob_lead(self, mask: np.ndarray, k: int) -> float | None:
        """Leading edge of the blob in ``mask`` (the liquid's sign) that is the liquid, or
        None; the first such blob also sets the inlet's first estimate."""
        b = self.blobs(mask)
        if b.count <= 1 or (self.direction is None and not self._detect_direction(b)):
            return None
        ws = self.small_size[0]
        trail = b.left if self.direction == "left-to-right" else ws - 1 - b.right
        if self.lead_s is None:
            limit = self._first_trail(self.direction)
        else:
            limit = self.lead_s + 2
        candidates = np.flatnonzero(b.big & (trail <= limit))
        if candidates.size == 0:
            return None
        lead = np.array([self._robust_lead(*b.mask(i)) for i in candidates])
        inside = self.in_gate(lead, k)
        candidates, lead = candidates[inside], lead[inside]
        if candidates.size == 0:
            return None
        best = candidates[np.argmax(b.area[candidates])]
        if self.lead_s is None and self.inlet.awaits_first_blob(self.direction):
            self.inlet.at_first_blob(b.labels == best + 1, float(trail[best]), self.direction)
        return float(lead[np.argmax(b.area[candidates])])

    def _first_trail(self, direction: str) -> float:
        """How far from the image's inlet-side edge (small px, oriented) the first blob of the
        liquid may begin: by the inlet's guess, else by the walls' beginning (a few px from the
        edge, as where a region at the edge is wet from the start and so in the background)."""
        guess = self.inlet.guess(direction)
        if guess is None:
            b = self.inlet.band
            guess = (b.start if direction == "left-to-right" else self.inlet.w - 1 - b.stop) if b.found else -1.0
        return max(guess / self.s.downscale + 3, 1)

    def _detect_direction(self, b: Blobs) -> bool:
        """Set the flow direction from the largest big blob joined to either end's inlet
        guess; False while there is none."""
        ws = self.small_size[0]
        reach = {d: self._first_trail(d) for d in DIRECTIONS[1:]}
        from_left = b.big & (b.left <= reach["left-to-right"]) & (b.right < ws - 2)
        from_right = b.big & (b.right >= ws - 1 - reach["right-to-left"]) & (b.left > 1)
        if not (from_left.any() or from_right.any()):
            return False
        best_left = b.area[from_left].max() if from_left.any() else 0
        best_right = b.area[from_right].max() if from_right.any() else 0
        self.direction = "left-to-right" if best_left >= best_right else "right-to-left"
        log.info("flow direction detected: %s", self.direction)
        return True

    def profile_lead(self, signed: np.ndarray, k: int, profile_noise: float) -> float | None:
        """Leading edge from the band's mean change along the channel (``signed``: the
        binned band's change against the background, times the liquid's sign), for a front
        too faint for MOG2's per-pixel test. Wet columns change by 4 ``profile_noise`` σ
        with the liquid's sign in most rows (short dry gaps :func:`bridged`); the wet run must
        start at the inlet (or behind the last front)."""
        if self.direction is None:
            return None
        if self.direction == "right-to-left":
            signed = signed[:, ::-1]
        profile = signed.mean(axis=0)
        wet = (profile > max(4.0 * profile_noise, 1.0)) & ((signed > 0).mean(axis=0) > 0.7)
        wet = bridged(wet[None, :].astype(np.uint8) * 255, self.s.downscale)[0] > 0
        if self.lead_s is None:
            guess = self.inlet.guess(self.direction)
            start = 0 if guess is None else int(max(guess / self.s.downscale, 0)) + 1
        else:
            start = int(max(self.lead_s - 4 - abs(self.v_s), 0))
        if start >= wet.size or not wet[start:start + 3].all():
            return None
        dry = np.flatnonzero(~wet[start:])
        lead = float(start + (dry[0] if dry.size else wet.size - start) - 1)
        return lead if self.in_gate(lead, k) else None

    def _robust_lead(self, blob: np.ndarray, left: int) -> float:
        """Leading edge of a blob (its mask within its bounding box, whose first column is
        ``left``): the 90th percentile of its rows' leading ends, so that a speck of dust
        touching the front cannot drag it ahead."""
        if self.direction == "right-to-left":  # oriented: the box's last column comes first
            blob, left = blob[:, ::-1], self.small_size[0] - left - blob.shape[1]
        ends = np.sort(left + blob.shape[1] - 1 - np.argmax(blob[:, ::-1], axis=1))
        i = 0.9 * (ends.size - 1)  # the 90th percentile, interpolated as np.percentile does
        lo = int(i)
        return float(ends[lo] + (i - lo) * (ends[min(lo + 1, ends.size - 1)] - ends[lo]))
