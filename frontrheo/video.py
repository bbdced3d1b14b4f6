"""Reading recordings as greyscale frames.

Three inputs, the common exports of high-speed cameras:

* a video container OpenCV decodes (AVI, MP4, ...),
* a multi-page TIFF stack (tifffile),
* a folder of numbered images (``img_0001.png`` ...; ordered by the last number in the name).

Frames come out as 2-D ``uint8`` arrays (or ``H × W × 3`` BGR with ``colour=True``). A
file that ends early is read up to where it breaks and :attr:`FrameSource.truncated` says
so. :func:`prefetch` decodes in a background thread, which overlaps decoding (OpenCV
releases the GIL) with tracking on two cores.

Each frame read has a frame number (:attr:`FrameSource.numbers`), from which time is
taken as number / fps: an image's number is the one in its name, so missing images keep
their gap (two images of the same number are refused); a video's frames are numbered by
the container's per-frame timestamps where it has them (a dropped frame leaves a gap),
else consecutively.
"""
from __future__ import annotations

import logging
import queue
import re
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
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
    numbers: list[int] = field(default_factory=list)  # frame number of each frame read
    images: list[Path] = field(default_factory=list, repr=False)  # an image folder's files, in order
    image_numbers: list[int] = field(default_factory=list, repr=False)
    colour: bool = False  # the recording holds colour frames

    def __iter__(self) -> Iterator[np.ndarray]:
        return self.frames()

    def frames(self, colour: bool = False) -> Iterator[np.ndarray]:
        """Yield the frames, grey (2-D) or, with ``colour``, BGR (H × W × 3)."""
        self.frames_read = 0
        self.numbers = []
        reader = {"video": self._iter_video, "tiff": self._iter_tiff, "images": self._iter_images}[self.kind]
        for number, frame in reader(colour):
            self.frames_read += 1
            self.numbers.append(number)
            yield frame
        if self.n_frames and self.frames_read < self.n_frames:
            if not self.truncated:  # once, however often the recording is read (the survey, then the tracker)
                log.warning("%s: read %d of the %d frames it announces (truncated?); analysing those",
                            self.path.name, self.frames_read, self.n_frames)
            self.truncated = True

    def read_at(self, indices, colour: bool = False) -> list[np.ndarray]:
        """The frames at ``indices`` (in the recording's order), by seeking (JPEG packets: read
        past, up to :data:`PACKETS_SKIPPED`); indices past the recording's end are left out."""
        out = []
        if self.kind == "images":
            for i in indices:
                if 0 <= i < len(self.images):
                    img = cv2.imread(str(self.images[i]), cv2.IMREAD_UNCHANGED)
                    if img is not None:
                        out.append(_convert(img, _depth_scale(img), colour))
            return out
        if self.kind == "tiff":
            import tifffile
            with tifffile.TiffFile(self.path) as tif:
                for k, img in enumerate(_tiff_pages(tif, self.n_frames)):
                    if k > max(indices, default=-1):
                        break
                    if k in indices:
                        out.append(_convert(img, _depth_scale(img), colour))
            return out
        cap = cv2.VideoCapture(str(self.path))
        packets, following = self._packets(cap), 0  # following: the frame the next read gives
        try:
            for i in indices:
                if packets and 0 <= i - following <= PACKETS_SKIPPED:
                    all(cap.grab() for _ in range(i - following))
                elif packets or cap.get(cv2.CAP_PROP_POS_FRAMES) != i:
                    cap.set(cv2.CAP_PROP_POS_FRAMES, i)
                ok, frame = cap.read()
                frame = _decoded(frame, packets, colour) if ok else None
                if frame is None:
                    break
                out.append(frame)
                following = i + 1
        finally:
            cap.release()
        return out

    @property
    def renumbered(self) -> int:
        """How many frames read so far carry a number other than their place in the order
        (gaps in an image sequence, or timestamps of dropped frames)."""
        return int(sum(n != k for k, n in enumerate(self.numbers)))

    def _packets(self, cap) -> bool:
        """Whether ``cap`` now yields MJPG's JPEG packets as they are (to grey, twice as fast)."""
        return self.codec == "MJPG" and cap.set(cv2.CAP_PROP_FORMAT, -1)

    def _iter_video(self, colour: bool):
        cap = cv2.VideoCapture(str(self.path))
        packets = self._packets(cap)
        clock = _Timestamps(self.fps)
        try:
            k = 0
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                number = clock.number(k, cap.get(cv2.CAP_PROP_POS_MSEC))
                frame = _decoded(frame, packets, colour)
                if frame is None:  # a damaged packet ends the recording, as a truncation does
                    break
                yield number, frame
                k += 1
        finally:
            cap.release()

    def _iter_tiff(self, colour: bool):
        import tifffile
        with tifffile.TiffFile(self.path) as tif:
            pages = _tiff_pages(tif, self.n_frames)
            scale = None
            for k, img in enumerate(pages):
                if scale is None:
                    scale = _depth_scale(img)
                yield k, _convert(img, scale, colour)

    def _iter_images(self, colour: bool):
        scale = None
        for number, p in zip(self.image_numbers, self.images):
            img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
            if img is None:
                break
            if scale is None:
                scale = _depth_scale(img)
            yield number, _convert(img, scale, colour)


class _Timestamps:
    """Frame numbers from a container's per-frame timestamps: round(t · fps) counted from
    the first frame, used while they increase by at least one frame; where they do not
    (no timestamps, a container that repeats them), frames are numbered in order."""

    def __init__(self, fps: float | None):
        self.fps = fps
        self.t0 = None
        self.last = -1
        self.trusted = fps is not None

    def number(self, k: int, msec: float) -> int:
        if not self.trusted or not np.isfinite(msec):
            return k
        if self.t0 is None:
            self.t0 = msec
        n = int(round((msec - self.t0) * 1e-3 * self.fps))
        if n <= self.last:  # repeated or decreasing timestamps carry no timing
            self.trusted = False
            return k
        self.last = n
        return n


#: JPEG packets read past rather than sought past: a read takes ~15 µs, OpenCV's seek 20–70 ms
PACKETS_SKIPPED = 1000  # (and among packets, a seek to the first frames lands a frame late)


def open_frames(path: str | Path) -> FrameSource:
    """Open a recording (video file, TIFF stack or image folder) for reading.

    Raises :class:`~frontrheo.errors.VideoError` with a one-line reason when the path is
    missing, empty, or holds nothing decodable.
    """
    path = Path(path)
    if not path.exists():
        raise VideoError(f"no such file or folder: {path}")
    if path.is_dir():
        numbers, images = _numbered_images(path)
        if not images:
            raise VideoError(f"{path}: folder holds no images ({', '.join(sorted(IMAGE_SUFFIXES))})")
        first = cv2.imread(str(images[0]), cv2.IMREAD_UNCHANGED)
        if first is None:
            raise VideoError(f"{images[0]}: not a readable image")
        h, w = first.shape[:2]
        return FrameSource(path, "images", len(images), None, w, h, images=images, image_numbers=numbers,
                           colour=_is_colour(first))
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
    return FrameSource(path, "video", max(n, 0), fps if fps and fps > 0 else None, w, h, codec,
                       colour=_is_colour(frame))


def _open_tiff(path: Path) -> FrameSource:
    import tifffile
    try:
        with _quiet_tifffile(), tifffile.TiffFile(path) as tif:
            n = max(len(tif.pages), _announced_pages(tif))
            first = tif.pages[0].asarray()
    except Exception as exc:
        raise VideoError(f"{path}: not a readable TIFF stack ({exc.__class__.__name__})") from None
    if first.ndim not in (2, 3):
        raise VideoError(f"{path}: TIFF pages have shape {first.shape}, expected 2-D images")
    return FrameSource(path, "tiff", n, None, first.shape[1], first.shape[0], colour=_is_colour(first))


def _announced_pages(tif) -> int:
    """The page count a stack's own description announces (tifffile's shaped series),
    which a truncated file no longer holds in its page chain."""
    series = tif.series[0] if tif.series else None
    if series is None or len(series.shape) < 3 or series.shape[-1] in (3, 4) and len(series.shape) == 3:
        return 0
    return int(series.shape[0])


def _tiff_pages(tif, announced: int):
    """The stack's pages as arrays, up to the first damaged one. A truncated stack whose
    pages lie contiguously (tifffile's own format) is read on past the broken page chain,
    frame by frame, as far as its bytes go."""
    with _quiet_tifffile():
        pages = list(tif.pages)
    for page in pages:
        try:
            yield page.asarray()
        except Exception:  # a damaged page ends the stack, like a truncated video
            return
    series = tif.series[0]
    if len(pages) >= announced or series.dataoffset is None:
        return
    first = pages[0]
    frame_bytes = int(np.prod(first.shape)) * first.dtype.itemsize
    stored = first.dtype.newbyteorder(tif.byteorder)
    fh = tif.filehandle
    for k in range(len(pages), announced):
        fh.seek(series.dataoffset + k * frame_bytes)
        data = fh.read(frame_bytes)
        if len(data) < frame_bytes:
            return
        yield np.frombuffer(data, stored).reshape(first.shape).astype(first.dtype)


@contextmanager
def _quiet_tifffile():
    """tifffile logs each broken page offset as an error line; frontrheo reports the
    truncation itself, once."""
    logger = logging.getLogger("tifffile")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def _numbered_images(folder: Path) -> tuple[list[int], list[Path]]:
    """The folder's images ordered by the last number in their names, with those numbers
    (consecutive from 0 when no name holds a number). Raises
    :class:`~frontrheo.errors.VideoError` for two images of the same number or a mix of
    numbered and unnumbered names."""
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]
    nums = [re.findall(r"\d+", p.stem) for p in files]
    if not any(nums):
        files.sort(key=lambda p: p.name)
        return list(range(len(files))), files
    if not all(nums):
        bare = next(p.name for p, n in zip(files, nums) if not n)
        raise VideoError(f"{folder}: {bare} has no frame number, unlike the other images")
    order = sorted(zip((int(n[-1]) for n in nums), files), key=lambda nf: (nf[0], nf[1].name))
    for (a, pa), (b, pb) in zip(order, order[1:]):
        if a == b:
            raise VideoError(f"{folder}: {pa.name} and {pb.name} both carry frame number {a}")
    return [n - order[0][0] for n, _ in order], [p for _, p in order]


def _depth_scale(img: np.ndarray) -> float:
    """Factor that maps a 16-bit (or float) image's range onto 0–255, from the first frame."""
    if img.dtype == np.uint8:
        return 1.0
    top = float(np.max(img))
    return 255.0 / top if top > 0 else 1.0


def _is_colour(img: np.ndarray) -> bool:
    """True for a 3- or 4-channel image whose channels differ (not grey stored as BGR)."""
    if img.ndim != 3 or img.shape[2] < 3:
        return False
    b, g, r = (img[..., i].astype(np.int16) for i in range(3))
    return bool(np.abs(b - g).max() > 2 or np.abs(g - r).max() > 2)


def _convert(img: np.ndarray, scale: float, colour: bool) -> np.ndarray:
    """Grey, or BGR uint8 with ``colour`` (a grey image gives three equal channels)."""
    if not colour:
        return _to_gray(img, scale)
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    elif img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    if img.dtype != np.uint8:
        img = np.clip(img.astype(np.float32) * scale, 0, 255).astype(np.uint8)
    return img


def _decoded(frame: np.ndarray, packet: bool, colour: bool) -> np.ndarray | None:
    """A frame as read (a JPEG ``packet``: None if damaged), to grey unless ``colour``."""
    if packet:
        return cv2.imdecode(frame.reshape(-1), cv2.IMREAD_COLOR if colour else cv2.IMREAD_GRAYSCALE)
    return frame if colour else _to_gray(frame)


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
