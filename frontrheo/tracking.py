"""Front tracking: MOG2 background subtraction, the liquid's contour, its leading edge.

The method of thesis §6.3 — MOG2 background subtraction, external contours, the largest
one's maximum x — made robust. Frames come in the tracker's view (:mod:`frontrheo.view`:
the channel horizontal, levelled); each one goes through these stages in turn:

* the channel band between the walls (:mod:`frontrheo.calibration`; the whole image
  without walls), and a copy binned by ``downscale`` and smoothed 3×3 for the coarse
  search, so that faint fronts clear MOG2's threshold;
* the dry channel's model (:mod:`frontrheo.dry_channel`): MOG2 learnt over ``warmup``
  frames, which yield no front, and frozen afterwards; each frame's illumination change
  against it divided out;
* the coarse detectors (:mod:`frontrheo.coarse_front`): only a change with the liquid's
  sign (``liquid``: darker or brighter than the dry channel) can be liquid, the front is
  the blob that spans the channel and is joined to the inlet (:mod:`frontrheo.inlet_position`)
  under a continuity gate, or the band profile's lead for a faint front (both across a
  narrow band the liquid does not change, such as an opaque electrode); a growing region
  of the other sign is a receding front, and is refused as such;
* the sub-pixel leading edge with a standard error (:mod:`frontrheo.front_refinement`);
* the trace ends when the front leaves the view or is lost; a trace that does not cross
  the channel consistently over a minimum distance is refused, with what was seen
  (:mod:`frontrheo.track_result`).

Image coordinate u has pixel centres at integers; positions are returned as the
distance in px from the image's inlet-side edge (u = −½), along the flow.
"""
from __future__ import annotations

from typing import Callable, Iterable

import cv2
import numpy as np

from .calibration import ChannelBand, find_channel
from .coarse_front import CoarseFront, bridged
from .dry_channel import DryChannel
from .edges import with_scatter
from .errors import TrackingError
from .front_refinement import FrontRefinement
from .inlet_position import InletPosition
from .track_result import Overlay, TrackResult, filling_positions, refusal
from .tracker_settings import DIRECTIONS, LIQUIDS, TrackerSettings

__all__ = ["DIRECTIONS", "LIQUIDS", "Overlay", "TrackResult", "TrackerSettings", "track_front"]


def track_front(frames: Iterable[np.ndarray], settings: TrackerSettings = TrackerSettings(),
                band: ChannelBand | None = None,
                progress: Callable[[int], None] | None = None) -> TrackResult:
    """Track the liquid front through ``frames`` (2-D uint8 arrays in the tracker's view).

    ``band`` defaults to :func:`~frontrheo.calibration.find_channel` on the first frame.
    ``progress`` is called with each frame index. Raises
    :class:`~frontrheo.errors.TrackingError` when no front enters the view, when it never
    moves, or when what moves is not a filling front.
    """
    tracker: _Tracker | None = None
    k = -1
    threads = cv2.getNumThreads()
    # one thread for OpenCV: on the binned band its worker threads cost more than they share
    # (their waiting took ~1 s of CPU over 2 000 frames) and would contend with the decoder's
    cv2.setNumThreads(1)
    try:
        for k, image in enumerate(frames):
            if tracker is None:
                tracker = _Tracker(image, settings, band or find_channel(image))
            if progress is not None:
                progress(k)
            if not tracker.step(k, image):
                break
    finally:
        cv2.setNumThreads(threads)
    if tracker is None:
        raise TrackingError("the recording holds no frames")
    return tracker.result(k + 1)


class _Tracker:
    """The per-frame state machine: warm-up, then detection, refinement and the trace,
    until the front leaves the view, is lost or the channel turns out to dry."""

    def __init__(self, first: np.ndarray, s: TrackerSettings, band: ChannelBand):
        self.s = s
        self.band = band
        self.h_img, self.w = first.shape
        sub_h = band.rows.stop - band.rows.start
        self.small_size = (self.w // s.downscale, sub_h // s.downscale)
        self.dry = DryChannel(s, (self.small_size[1], self.small_size[0]))
        self.inlet = InletPosition(s, band, self.w)
        self.front = CoarseFront(s, self.small_size, self.inlet)
        self.refinement = FrontRefinement(s, band, self.w, self.dry)
        self.frames: list[int] = []
        self.x: list[float] = []
        self.err: list[float] = []
        self.end_reason = "end of recording"
        self.kymo: list[np.ndarray] = []
        self.held: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []  # the warm-up's frames

    def step(self, k: int, image: np.ndarray) -> bool:
        """Process frame ``k``; False once the trace has ended."""
        if image.shape != (self.h_img, self.w):
            raise TrackingError(f"frame {k} has shape {image.shape}, the first had {(self.h_img, self.w)}")
        s, front, dry = self.s, self.front, self.dry
        sub = image[self.band.rows]
        small = cv2.resize(sub, self.small_size, interpolation=cv2.INTER_AREA) if s.downscale > 1 else sub
        small = cv2.blur(small, (3, 3))  # a third of the noise: faint fronts clear MOG2's threshold
        small, sub = dry.levelled(small, sub, front)
        if k < s.warmup:
            dry.add(small, sub)
            self.held.append((k, small, sub.copy(), image.copy()))
            return True
        if not dry.learnt:
            dry.learn()
            held, self.held = self.held, []
            for j, small_j, sub_j, image_j in held:  # the warm-up, tracked against the background it taught
                if not self._detect(j, small_j, sub_j, image_j):
                    return False
        return self._detect(k, small, sub, image)

    def _detect(self, k: int, small: np.ndarray, sub: np.ndarray, image: np.ndarray) -> bool:
        """The front in frame ``k`` (its levelled binned band ``small`` and band ``sub``)."""
        s, front, dry = self.s, self.front, self.dry
        self.kymo.append(small.mean(axis=0).astype(np.uint8))
        mask = bridged(dry.foreground(small), s.downscale)
        signed = s.sign * (small.astype(np.float32) - dry.small)
        if front.detections < 30 or k % 8 == 0:  # once a front is well tracked, a sample suffices
            front.watch_receding(mask & (signed < 0).astype(np.uint8) * 255, 1 if front.detections < 30 else 8)
            if front.lead_s is None and front.receding >= 2 * s.lost_frames:
                self.end_reason = "the channel dries from one end"  # refused in result()
                return False
        lead_s = front.blob_lead(mask & (signed > 0).astype(np.uint8) * 255, k)
        if lead_s is None or (front.lead_s is not None and lead_s < front.lead_s - 1):
            # no blob, or one behind the last front: only part of the liquid
            lead_s = front.profile_lead(signed, k, dry.profile_noise)
        if lead_s is None:
            if front.lead_s is not None and k - front.last_k > s.lost_frames:
                self.end_reason = f"front lost after frame {front.last_k}"
                return False
            return True
        coarse_u = (lead_s + 0.5) * s.downscale - 0.5
        if coarse_u >= self.w - 1 - (s.edge_reach_px + s.downscale + 2):
            self.end_reason = f"front left the view at frame {k}"
            return False
        self.inlet.settle(lead_s, sub, dry.full, front.direction)
        if s.refine:
            tip = self.refinement.tip(sub, coarse_u, k, image, front.direction, self.inlet.liquid_from(front.direction))
        else:
            tip = (coarse_u, s.downscale / np.sqrt(12.0))
        front.advance(lead_s, k)
        if tip is not None:  # None: not refinable yet (entering front): no position rather than a coarse one
            self.frames.append(k)
            self.x.append(tip[0] + 0.5)
            self.err.append(tip[1])
        return True

    def result(self, frames_read: int) -> TrackResult:
        """The trace, once it is a filling front's (:func:`~frontrheo.track_result.filling_positions`)."""
        front = self.front
        if frames_read <= self.s.warmup:
            raise refusal(f"only {frames_read} frames read, no more than the {self.s.warmup} warm-up frames that "
                          "learn the dry channel", self.band, front.direction, self.s.axis)
        x = filling_positions(self.x, self.s, self.band, front.direction, self.w, front.receding, front.detections)
        kymo = np.stack(self.kymo) if self.kymo else None
        return TrackResult(np.asarray(self.frames), x, with_scatter(self.frames, x, np.asarray(self.err)),
                           front.direction, self.band, frames_read, self.end_reason, self.w,
                           self.refinement.overlay, self.inlet.px, self.inlet.source or "image edge", kymo,
                           self.refinement.group)
