"""The tracker's view of a recording: the channel horizontal, whatever the camera did.

A :class:`View` turns a raw frame (grey or BGR) into the image the tracker works on: the
region of interest cut out, a colour recording reduced to its channel of most contrast
(turned so that the liquid keeps the sign it has in grey), a vertical channel turned a
quarter clockwise (a liquid moving up then moves left to right), and a tilted channel
rotated level. ``u`` is the position along the channel in that image (px, pixel centres
at integers), ``v`` across it. :meth:`View.to_raw` maps such points back into the
recording, to draw on it and to report positions in the recording's own pixels.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

@dataclass(frozen=True)
class View:
    """``roi`` (x, y, w, h) in raw px or None; ``channel`` the BGR index a colour
    recording is read in (None: grey), ``invert`` to flip that channel's sign; ``axis``
    "horizontal" or "vertical"; ``tilt_deg`` the channel's tilt in the turned image,
    rotated away about the image centre."""

    raw_shape: tuple[int, int]
    roi: tuple[int, int, int, int] | None = None
    channel: int | None = None
    invert: bool = False
    axis: str = "horizontal"
    tilt_deg: float = 0.0

    @property
    def crop_shape(self) -> tuple[int, int]:
        return self.raw_shape if self.roi is None else (self.roi[3], self.roi[2])

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) of the tracker's image."""
        h, w = self.crop_shape
        return (w, h) if self.axis == "vertical" else (h, w)

    def grey(self, frame: np.ndarray) -> np.ndarray:
        """The cropped frame as one uint8 plane (colour: the chosen channel)."""
        if self.roi is not None:
            x, y, w, h = self.roi
            frame = frame[y:y + h, x:x + w]
        if frame.ndim == 3:
            if self.channel is None:
                frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
            else:
                frame = frame[..., self.channel]
                if self.invert:
                    frame = 255 - frame
        return np.ascontiguousarray(frame)

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        """The tracker's image of a raw frame."""
        img = self.grey(frame)
        if self.axis == "vertical":
            img = cv2.rotate(img, cv2.ROTATE_90_CLOCKWISE)
        if self.tilt_deg != 0.0:
            h, w = img.shape
            img = cv2.warpAffine(img, self._rotation(), (w, h), flags=cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_REPLICATE)
        return img

    def _rotation(self) -> np.ndarray:
        """The affine map from the turned image to the levelled one: a rotation about the
        centre by the tilt (a channel whose rows fall to the right, tilt < 0, turns clockwise)."""
        h, w = self.shape
        return cv2.getRotationMatrix2D((0.5 * (w - 1), 0.5 * (h - 1)), self.tilt_deg, 1.0)

    def to_raw(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        """Raw-frame (x, y) px of the tracker's image points (u, v)."""
        u, v = np.asarray(u, float), np.asarray(v, float)
        if self.tilt_deg != 0.0:
            inv = cv2.invertAffineTransform(self._rotation())
            u, v = inv[0, 0] * u + inv[0, 1] * v + inv[0, 2], inv[1, 0] * u + inv[1, 1] * v + inv[1, 2]
        if self.axis == "vertical":
            h_crop = self.crop_shape[0]
            x, y = v, h_crop - 1 - u  # the quarter turn clockwise, undone
        else:
            x, y = u, v
        if self.roi is not None:
            x, y = x + self.roi[0], y + self.roi[1]
        return x, y

    def along(self, raw_px: float) -> float:
        """The tracker's u of a raw pixel coordinate along the flow axis (a column of a
        horizontal channel, a row of a vertical one), on the channel's centre line."""
        if self.axis == "vertical":
            return self.crop_shape[0] - 1 - (raw_px - (self.roi[1] if self.roi else 0))
        return raw_px - (self.roi[0] if self.roi else 0)

    def describe(self) -> dict:
        """How the recording was turned, for summary.json."""
        return {"roi_px": None if self.roi is None else list(self.roi), "axis": self.axis,
                "tilt_deg": self.tilt_deg, "colour_channel": None if self.channel is None else "BGR"[self.channel],
                "colour_inverted": self.invert}


def raw_direction(axis: str, tracked: str) -> str:
    """The way the liquid moves in the recording itself: the tracker's left-to-right or
    right-to-left, read as up or down where the survey turned a vertical channel."""
    if axis == "vertical":
        return "up" if tracked == "left-to-right" else "down"
    return tracked
