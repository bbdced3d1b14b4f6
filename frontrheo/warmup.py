"""The dry channel from warm-up frames that may already hold a moving front.

A front that moves during the warm-up wets part of the channel in some of its frames;
their plain mean smears it into the background: a dark trail across the flow, read as a
pair of walls, and liquid the tracker no longer sees against itself. Filling only adds
liquid, so a pixel is dry in the warm-up frames before it changed with the liquid's sign
against the first frame: :func:`wetted` marks, per frame, the pixels wet by then,
:func:`dry_mean` averages each pixel over its dry frames and :func:`dried` puts that
mean in the wet pixels' place. Without a front in the warm-up nothing is marked and the
mean is the plain one.
"""
from __future__ import annotations

import cv2
import numpy as np

from .robust import median

#: the box the change is averaged over before its test, and the wet pixels dilated by
BOX = 5
#: a pixel is wet where its averaged change exceeds this many noise σ (and 2 grey levels)
SIGMAS = 5.0


def wetted(changes: list[np.ndarray]) -> list[np.ndarray]:
    """Per warm-up frame, the pixels wet by then (bool), from each frame's ``changes``
    against the first frame with the liquid's sign (illumination divided out)."""
    kernel = np.ones((BOX, BOX), np.uint8)
    boxed = [cv2.blur(np.asarray(c, np.float32), (BOX, BOX)) for c in changes[1:]]
    if not boxed:
        return [np.zeros(np.shape(changes[0]), bool)]
    # the noise of the averaged change, robustly, from the frame least changed (the first after)
    noise = 1.4826 * float(median(np.abs(boxed[0] - median(boxed[0]))))
    out = [np.zeros(boxed[0].shape, bool)]
    for b in boxed:
        wet = (b > max(SIGMAS * noise, 2.0)).astype(np.uint8)
        out.append(out[-1] | (cv2.dilate(wet, kernel) > 0))
    return out


def dry_mean(frames: list[np.ndarray], wet: list[np.ndarray]) -> np.ndarray:
    """Each pixel's mean over the frames in which it is dry (float32; the first frame's
    wet pixels, wet from the start, are nobody's business here)."""
    total = np.zeros(np.shape(frames[0]), np.float64)
    count = np.zeros(np.shape(frames[0]), np.float64)
    for f, w in zip(frames, wet):
        total += np.where(w, 0.0, f)
        count += ~w
    return (total / count).astype(np.float32)


def dried(frames: list[np.ndarray], wet: list[np.ndarray], mean: np.ndarray) -> list[np.ndarray]:
    """The frames with their wet pixels replaced by the dry ``mean`` (the frames' dtype)."""
    return [np.where(w, mean, f).astype(f.dtype) if w.any() else f for f, w in zip(frames, wet)]
