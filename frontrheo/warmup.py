"""The dry channel from warm-up frames that may already hold a moving front.

A front that moves during the warm-up wets part of the channel in some of its frames;
their plain mean smears it into the background: a dark trail across the flow, read as a
pair of walls, and liquid the tracker no longer sees against itself. Filling only adds
liquid, so a pixel is dry in the warm-up frames before it changed with the liquid's sign
against the first frame: :func:`wetted` marks, per frame, the pixels wet by then (a
change clear of the noise averaged over a small box, and in the pixel itself),
:func:`dry_mean` averages each pixel over its dry frames and :func:`dried` puts that
mean in the wet pixels' place. Without a front in the warm-up nothing is marked and the
mean is the plain one.
"""
from __future__ import annotations

import cv2
import numpy as np

from .robust import median

#: the box the change is averaged over before its test
BOX = 5
#: a pixel is wet where its averaged change exceeds this many of its noise σ (and 2 grey levels) ...
SIGMAS = 5.0
#: ... and its own change this many of its own: an unchanged wall beside the liquid stays dry
OWN_SIGMAS = 2.0


def wetted(changes: list[np.ndarray]) -> list[np.ndarray]:
    """Per warm-up frame, the pixels wet by then (bool), from each frame's ``changes``
    against the first frame with the liquid's sign (illumination divided out)."""
    changes = [np.asarray(c, np.float32) for c in changes]
    if len(changes) < 2:
        return [np.zeros(changes[0].shape, bool)]
    boxed = [cv2.blur(c, (BOX, BOX)) for c in changes[1:]]
    # the noises, robustly, from the frame least changed (the first after the first)
    noise_box, noise_own = (1.4826 * float(median(np.abs(d - median(d)))) for d in (boxed[0], changes[1]))
    out = [np.zeros(boxed[0].shape, bool)]
    for own, b in zip(changes[1:], boxed):
        out.append(out[-1] | ((b > max(SIGMAS * noise_box, 2.0)) & (own > OWN_SIGMAS * noise_own)))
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
