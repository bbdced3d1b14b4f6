"""Reading recordings as greyscale frames.

Three inputs, the common exports of high-speed cameras:

* a video container OpenCV decodes (AVI, MP4, ...),
* a multi-page TIFF stack (tifffile),
* a folder of numbered images (``img_0001.png`` ...; natural sort by the last number).

Frames come out as 2-D ``uint8`` arrays. A file that ends early is read up to where it
breaks and :attr:`FrameSource.truncated` says so. :func:`prefetch` decodes in a background
thread, which overlaps decoding (OpenCV releases the GIL) with tracking on two cores.
"""
from __future__ import annotations

import logging
import queue
import re
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from .errors import VideoError

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = {".png", ".tif", ".tiff", ".bmp", ".jpg", ".jpeg"}
TIFF_SUFFIXES = {".tif", ".tiff"}


@dataclass
class FrameSource:
    """An opened recording. Iterate to get frames; ``fps`` is the container's rate (None
    when it has none), ``n_frames`` the count it announces (may be wrong or 0)."""

    path: Path
    kind: str
    n_frames: int
    fps: float | None
    width: int
    height: int
    codec: str = ""  # the container's FourCC, e.g. "MJPG"
    truncated: bool = False
    frames_read: int = 0

    def __iter__(self) -> Iterator[np.ndarray]:
        reader = {"video": self._iter_video, "tiff": self._iter_tiff, "images": self._iter_images}[self.kind]
        for frame in reader():
            self.frames_read += 1
            yield frame
        if self.n_frames and self.frames_read < self.n_frames:
            self.truncated = True
            log.warning("%s: read %d of the %d frames it announces (truncated?); analysing those",
                        self.path.name, self.frames_read, self.n_frames)

    def _iter_video(self):
        cap = cv2.VideoCapture(str(self.path))
        # MJPG: take the JPEG packets as they are and decode them straight to grey, which
        # skips the chroma planes and the colour conversion (about twice as fast)
        packets = self.codec == "MJPG" and cap.set(cv2.CAP_PROP_FORMAT, -1)
        try:
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                if packets:
                    frame = cv2.imdecode(frame.reshape(-1), cv2.IMREAD_GRAYSCALE)
                    if frame is None:  # a damaged packet ends the recording, as a truncation does
                        break
                    yield frame
                else:
                    yield _to_gray(frame)
        finally:
            cap.release()

    def _iter_tiff(self):
        import tifffile
        with tifffile.TiffFile(self.path) as tif:
            scale = None
            for page in tif.pages:
                try:
                    img = page.asarray()
                except Exception:  # a damaged page ends the stack, like a truncated video
                    break
                if scale is None:
                    scale = _depth_scale(img)
                yield _to_gray(img, scale)

    def _iter_images(self):
        scale = None
        for p in _numbered_images(self.path):
            img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
            if img is None:
                break
            if scale is None:
                scale = _depth_scale(img)
            yield _to_gray(img, scale)


def open_frames(path: str | Path) -> FrameSource:
    """Open a recording (video file, TIFF stack or image folder) for reading.

    Raises :class:`~frontrheo.errors.VideoError` with a one-line reason when the path is
    missing, empty, or holds nothing decodable.
    """
    path = Path(path)
    if not path.exists():
        raise VideoError(f"no such file or folder: {path}")
    if path.is_dir():
        images = _numbered_images(path)
        if not images:
            raise VideoError(f"{path}: folder holds no images ({', '.join(sorted(IMAGE_SUFFIXES))})")
        first = cv2.imread(str(images[0]), cv2.IMREAD_UNCHANGED)
        if first is None:
            raise VideoError(f"{images[0]}: not a readable image")
        h, w = first.shape[:2]
        return FrameSource(path, "images", len(images), None, w, h)
    if path.stat().st_size == 0:
        raise VideoError(f"{path}: file is empty")
    if path.suffix.lower() in TIFF_SUFFIXES:
        return _open_tiff(path)
    cap = cv2.VideoCapture(str(path))
    try:
        ok, frame = cap.read() if cap.isOpened() else (False, None)
        if not ok:
            raise VideoError(f"{path}: not a video OpenCV can decode (corrupt or unsupported)")
        fps = cap.get(cv2.CAP_PROP_FPS)
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        fourcc = int(cap.get(cv2.CAP_PROP_FOURCC))
    finally:
        cap.release()
    h, w = frame.shape[:2]
    codec = "".join(chr((fourcc >> (8 * i)) & 0xFF) for i in range(4)).strip("\x00 ")
    return FrameSource(path, "video", max(n, 0), fps if fps and fps > 0 else None, w, h, codec)


def _open_tiff(path: Path) -> FrameSource:
    import tifffile
    try:
        with tifffile.TiffFile(path) as tif:
            n = len(tif.pages)
            first = tif.pages[0].asarray()
    except Exception as exc:
        raise VideoError(f"{path}: not a readable TIFF stack ({exc.__class__.__name__})") from None
    if first.ndim not in (2, 3):
        raise VideoError(f"{path}: TIFF pages have shape {first.shape}, expected 2-D images")
    return FrameSource(path, "tiff", n, None, first.shape[1], first.shape[0])


def _numbered_images(folder: Path) -> list[Path]:
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]

    def key(p: Path):
        nums = re.findall(r"\d+", p.stem)
        return (int(nums[-1]) if nums else -1, p.name)

    return sorted(files, key=key)


def _depth_scale(img: np.ndarray) -> float:
    """Factor that maps a 16-bit (or float) image's range onto 0–255, from the first frame."""
    if img.dtype == np.uint8:
        return 1.0
    top = float(np.max(img))
    return 255.0 / top if top > 0 else 1.0


def _to_gray(img: np.ndarray, scale: float = 1.0) -> np.ndarray:
    if img.ndim == 3:
        if img.shape[2] == 4:
            img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY)
        elif img.shape[2] == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        else:
            img = img[..., 0]
    if img.dtype != np.uint8:
        img = np.clip(img.astype(np.float32) * scale, 0, 255).astype(np.uint8)
    return img


def prefetch(frames, depth: int = 16):
    """Iterate ``frames`` in a background thread, ``depth`` frames ahead.

    Stops the producer if the consumer stops early (break, exception).
    """
    q: queue.Queue = queue.Queue(maxsize=depth)
    done = object()
    stop = threading.Event()

    def produce():
        try:
            for f in frames:
                while not stop.is_set():
                    try:
                        q.put(f, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if stop.is_set():
                    return
        except BaseException as exc:  # hand the producer's error to the consumer
            q.put(exc)
        q.put(done)

    th = threading.Thread(target=produce, daemon=True)
    th.start()
    try:
        while True:
            item = q.get()
            if item is done:
                return
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        th.join(timeout=2.0)
