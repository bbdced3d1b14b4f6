"""The front tracker's model of the dry channel, on the band between the walls.

MOG2 (shadows off) learns the channel during the warm-up frames and is frozen afterwards,
so a slow or pinned front is never absorbed; its variances start at the sensor noise
measured over the warm-up. The warm-up's mean images, at full resolution and binned, are
the background the liquid's change is measured against; a front moving in the warm-up is
left out of both, and of MOG2's training (:mod:`frontrheo.warmup`). Each frame's
illumination change against them — a gain plane fitted over the channel still dry ahead
of the front (:mod:`frontrheo.illumination`) — is divided out: lamp drift, auto exposure
and flicker alike, with or without walls.
"""
from __future__ import annotations

import cv2
import numpy as np

from .coarse_front import CoarseFront
from .illumination import GainPlane
from .tracker_settings import TrackerSettings
from .warmup import dried, dry_mean, wetted

#: the illumination's plane is refitted every this many frames, its level every frame
PLANE_EVERY = 8


class DryChannel:
    """The background of the band (rows × u) and of its binned copy (``small_shape``),
    learnt over ``s.warmup`` frames: :meth:`add` each warm-up frame, then :meth:`learn`.
    ``full`` and ``small`` are the mean images (float32), ``noise`` the full-resolution
    sensor noise and ``profile_noise`` that of the binned band's column means (grey levels)."""

    def __init__(self, s: TrackerSettings, small_shape: tuple[int, int]):
        self.s = s
        self.mog = None  # built at the end of the warm-up, from its frames
        self.warm: list[np.ndarray] = []
        self.kernel = np.ones((5, 5), np.uint8)  # opens away specks the 3×3 smoothing spread
        self.warm_full: list[np.ndarray] = []
        self.full = self.small = self.gain_ref = None
        self.gain = GainPlane(small_shape)
        self.levellings = 0
        self.noise = 1.0
        self.profile_noise = 1.0

    @property
    def learnt(self) -> bool:
        return self.mog is not None

    def add(self, small: np.ndarray, sub: np.ndarray) -> None:
        """One warm-up frame: the binned band ``small`` and the full-resolution ``sub``."""
        self.warm.append(small)
        self.warm_full.append(sub)

    def learn(self) -> None:
        """The background from the warm-up frames, and MOG2 trained on them."""
        warm = self.s.warmup
        wet = wetted([self.s.sign * (f.astype(np.float32) - self.warm[0]) for f in self.warm])
        shape = self.warm_full[0].shape[::-1]
        self.full = dry_mean(self.warm_full, [cv2.resize(w.view(np.uint8), shape, interpolation=cv2.INTER_NEAREST) > 0
                                              for w in wet])
        self.small = dry_mean(self.warm, wet)
        self.warm, self.warm_full = dried(self.warm, wet, self.small), []
        profiles = np.stack(self.warm).astype(np.float32).mean(axis=1)  # frames × columns
        self.profile_noise = float(np.median(np.std(profiles, axis=0, ddof=1))) if warm > 1 else 1.0
        self.gain_ref = self.gain.blocks(self.small)
        self.mog = self._trained_model()

    def foreground(self, small: np.ndarray) -> np.ndarray:
        """MOG2's foreground mask of the binned band against the frozen model, opened."""
        mask = self.mog.apply(small, learningRate=0)
        return cv2.morphologyEx(mask, cv2.MORPH_OPEN, self.kernel)

    def levelled(self, small: np.ndarray, sub: np.ndarray, front: CoarseFront):
        """``small`` and ``sub`` with the illumination change against the background
        divided out (the gain fitted over the channel still dry ahead of ``front``); the
        first frame is the reference that levels the warm-up."""
        blocks = self.gain.blocks(small)
        if self.gain_ref is None:
            self.gain_ref = blocks
        self.gain.fit(blocks, self.gain_ref, self._dry_blocks(front), level_only=self.levellings % PLANE_EVERY != 0)
        self.levellings += 1
        if self.gain.negligible:
            return small, sub
        g = self.gain.field()
        small = cv2.convertScaleAbs(small.astype(np.float32) / g)
        g_full = cv2.resize(g, (sub.shape[1], sub.shape[0]), interpolation=cv2.INTER_LINEAR)
        sub = cv2.convertScaleAbs(sub.astype(np.float32) / g_full)
        return small, sub

    def _dry_blocks(self, front: CoarseFront) -> np.ndarray:
        """Blocks of the binned band ahead of the front (all of it before the front is
        seen: the gain's robust fit leaves out the liquid that has just entered)."""
        gw, gh, b = self.gain.gw, self.gain.gh, self.gain.block
        if front.lead_s is None:
            return np.ones(gw * gh, bool)
        u = (np.arange(gw) + 0.5) * b  # small px, image orientation
        return np.tile(front.ahead(u, 2 * b), gh)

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
            # the 3×3 blur and the binning averaged 9·ds² pixels: the full-resolution noise
            self.noise = float(np.sqrt(max(var, 0.25)) * 3.0 * self.s.downscale)
        for small in self.warm:
            mog.apply(small, learningRate=-1)
        self.warm = []
        return mog
