"""Illumination changes: a lamp that warms up, auto exposure, flicker.

The change of a frame against the background is modelled as a gain, a plane
g(u, v) = a + b u + c v over the image, fitted to the ratio frame / background over the
pixels known to be dry (ahead of the front). Dividing the frame by g keeps the
background model of the dry channel current without learning the liquid into it, and
needs no walls or reference region outside the channel.
"""
from __future__ import annotations

import cv2
import numpy as np

from .robust import median

#: a gain within this of 1 everywhere is left uncorrected
NEGLIGIBLE = 2e-3


class GainPlane:
    """Fits and applies g(u, v) on images of one shape (h, w), from block means."""

    def __init__(self, shape: tuple[int, int], block: int = 8):
        h, w = shape
        self.block = block
        self.gh, self.gw = max(h // block, 1), max(w // block, 1)
        v, u = np.mgrid[0:self.gh, 0:self.gw].astype(np.float64)
        self.grid = np.stack([np.ones(u.size), (u.ravel() + 0.5) * w / self.gw, (v.ravel() + 0.5) * h / self.gh], 1)
        self.coef = np.array([1.0, 0.0, 0.0])
        self.u = np.arange(w, dtype=np.float32)[None, :]
        self.v = np.arange(h, dtype=np.float32)[:, None]

    def blocks(self, image: np.ndarray) -> np.ndarray:
        """Block means of ``image`` (cropped to whole blocks), flattened."""
        b = self.block
        img = np.asarray(image[: self.gh * b, : self.gw * b], np.float32)
        return cv2.resize(img, (self.gw, self.gh), interpolation=cv2.INTER_AREA).ravel()

    def fit(self, image_blocks: np.ndarray, reference_blocks: np.ndarray, dry_blocks: np.ndarray,
            level_only: bool = False) -> None:
        """Fit the gain to the dry blocks (bool, flattened), robustly: blocks far from the
        median ratio (liquid that slipped in, dust) are left out before the plane is
        fitted, and blocks off the plane after. With ``level_only``, or dry blocks spanning
        less than a quarter of the width, only the level a is refitted, the slopes kept
        (lamp drift is slow; flicker moves the level)."""
        use = dry_blocks & (reference_blocks > 1.0)
        if np.count_nonzero(use) < 3:
            return
        ratio = image_blocks[use] / reference_blocks[use]
        A = self.grid[use]
        level = ratio - A[:, 1:] @ self.coef[1:]
        mid = float(median(level))
        keep = np.abs(level - mid) <= max(0.03, 4.0 * 1.4826 * float(median(np.abs(level - mid))))
        kept = int(np.count_nonzero(keep))
        if level_only or kept < 12 or np.ptp(A[keep, 1]) < 0.25 * self.gw * self.block:
            self.coef[0] = float(median(level[keep]))
            return
        coef = np.linalg.lstsq(A[keep], ratio[keep], rcond=None)[0]
        res = ratio - A @ coef
        keep &= np.abs(res) <= max(3.0 * 1.4826 * float(median(np.abs(res[keep]))), 0.005)
        if np.count_nonzero(keep) >= 12:
            coef = np.linalg.lstsq(A[keep], ratio[keep], rcond=None)[0]
        self.coef = coef

    @property
    def negligible(self) -> bool:
        a, b, c = self.coef
        h, w = self.v.shape[0], self.u.shape[1]
        return abs(a - 1.0) + abs(b) * w + abs(c) * h < NEGLIGIBLE

    def field(self) -> np.ndarray:
        """g(u, v) on the image's pixels (float32)."""
        a, b, c = self.coef
        return (a + b * self.u + c * self.v).astype(np.float32)
