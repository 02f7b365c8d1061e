"""Streaming video and audio access with PyAV (frames are never all held in memory).

Frame times are read from each frame's presentation timestamp (``pts * time_base``) in
seconds on the file's own timeline; nothing assumes 60 fps (GoPro "60 fps" is often
60000/1001). Decoding uses FFmpeg frame threads (``thread_type = "AUTO"``).
"""

from __future__ import annotations

import functools
from collections.abc import Generator, Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import DataFileError

__all__ = [
    "AudioTrack",
    "RoiConverter",
    "frame_gray",
    "iter_frames",
    "VideoInfo",
    "iter_gray_frames",
    "iter_roi_frames",
    "probe_video",
    "read_audio",
]


def _av() -> Any:
    return require("av", extra="vision", purpose="sloshlab.vision video access")


@functools.cache
def _cv2() -> Any:
    # cached: an import lookup per frame is measurable next to a small region's work
    return require("cv2", extra="vision", purpose="sloshlab.vision")


def _open(path: str | Path) -> Any:
    av = _av()
    p = Path(path)
    if not p.is_file():
        msg = f"video {p} does not exist"
        raise DataFileError(msg)
    try:
        return av.open(str(p))
    except (av.error.FFmpegError, OSError) as err:
        msg = f"{p} cannot be opened as a video: {err}"
        raise DataFileError(msg) from err


@dataclass(frozen=True)
class VideoInfo:
    """What a video file holds.

    Attributes
    ----------
    path : Path
        The file.
    width, height : int
        Frame size [px].
    fps : float
        Average frame rate from the stream [Hz] (e.g. 59.94 for 60000/1001).
    n_frames : int
        Frame count from the container (0 if unknown).
    duration : float
        Stream duration [s] (0 if unknown).
    has_audio : bool
        Whether an audio stream exists.
    audio_rate : int
        Audio sample rate [Hz] (0 without audio).
    """

    path: Path
    width: int
    height: int
    fps: float
    n_frames: int
    duration: float
    has_audio: bool
    audio_rate: int


def probe_video(path: str | Path) -> VideoInfo:
    """Read the stream properties of a video file without decoding it.

    Raises
    ------
    DataFileError
        If the file is missing, unreadable or has no video stream.
    """
    with _open(path) as c:
        if not c.streams.video:
            msg = f"{path} has no video stream"
            raise DataFileError(msg)
        vs = c.streams.video[0]
        rate = vs.average_rate or vs.guessed_rate or Fraction(0)
        dur = float(vs.duration * vs.time_base) if vs.duration and vs.time_base else 0.0
        has_audio = bool(c.streams.audio)
        ar = int(c.streams.audio[0].rate or 0) if has_audio else 0
        return VideoInfo(
            Path(path),
            int(vs.codec_context.width),
            int(vs.codec_context.height),
            float(rate),
            int(vs.frames or 0),
            dur,
            has_audio,
            ar,
        )


def _plane(frame: Any, i: int, h: int, w: int) -> NDArray[np.uint8]:
    pl = frame.planes[i]
    buf = np.frombuffer(pl, np.uint8)
    return buf[: pl.line_size * h].reshape(h, pl.line_size)[:, :w]


def iter_frames(
    path: str | Path, *, max_frames: int | None = None
) -> Generator[tuple[float, Any], None, None]:
    """Yield ``(t, frame)``: presentation time [s] and the decoded ``av.VideoFrame``.

    Frames are decoded one at a time with FFmpeg frame threads; use :func:`frame_gray`
    and :class:`RoiConverter` to get pixels.

    Raises
    ------
    DataFileError
        No video stream, a frame without timestamp, or a frame whose size differs from
        the stream's.
    """
    with _open(path) as c:
        if not c.streams.video:
            msg = f"{path} has no video stream"
            raise DataFileError(msg)
        vs = c.streams.video[0]
        vs.thread_type = "AUTO"
        W, H = vs.codec_context.width, vs.codec_context.height
        for n, fr in enumerate(c.decode(vs)):
            if max_frames is not None and n >= max_frames:
                break
            if fr.width != W or fr.height != H:
                msg = f"{path}: frame {n} is {fr.width}x{fr.height}, the stream is {W}x{H}"
                raise DataFileError(msg)
            yield _frame_time(fr, path, n), fr


_YUV = ("yuv420p", "yuvj420p", "yuv422p", "yuvj422p", "yuv444p", "yuvj444p", "nv12")


def frame_gray(fr: Any) -> NDArray[np.uint8]:
    """Return the luma plane of a decoded frame as a (H, W) uint8 array (a copy)."""
    if fr.format.name in _YUV:
        return _plane(fr, 0, fr.height, fr.width).copy()
    return np.asarray(fr.to_ndarray(format="gray"))


class RoiConverter:
    """Convert only a region of decoded YUV 4:2:0 frames to BGR.

    Converting a 480x280 region (``cv2.COLOR_YUV2BGR_I420``) is far cheaper than the full
    1080p frame.

    Parameters
    ----------
    roi : tuple of int
        ``(x0, y0, x1, y1)`` [px], half-open; enlarged to even coordinates
        (see :attr:`roi`).
    half : bool, optional
        Return the region at half resolution, on the grid of the 4:2:0 chroma planes
        (luma averaged over 2x2 pixels, chroma as coded). Pixel ``(i, j)`` of the
        result is centred on full-frame pixel ``(x0 + 2 j + 0.5, y0 + 2 i + 0.5)``. Four
        times fewer pixels to process, with the colour resolution the video really has.
    """

    def __init__(self, roi: tuple[int, int, int, int], *, half: bool = False) -> None:
        x0, y0, x1, y1 = (int(v) for v in roi)
        x0, y0 = x0 - x0 % 2, y0 - y0 % 2
        x1, y1 = x1 + x1 % 2, y1 + y1 % 2
        if not (0 <= x0 < x1 and 0 <= y0 < y1):
            msg = f"invalid region {roi}"
            raise DataFileError(msg)
        self.roi = (x0, y0, x1, y1)
        self.half = bool(half)
        w, h = x1 - x0, y1 - y0
        # limited-range (16-235 / 16-240) BT.601 YCbCr to full range, for COLOR_YCrCb2BGR
        lut = np.empty((256, 1, 3), np.uint8)
        k = np.arange(256, dtype=np.float64)
        lut[:, 0, 0] = np.clip(np.round((k - 16.0) * 255.0 / 219.0), 0, 255)
        lut[:, 0, 1] = np.clip(np.round((k - 128.0) * 255.0 / 224.0 + 128.0), 0, 255)
        lut[:, 0, 2] = lut[:, 0, 1]
        self._range_lut = lut
        self._lut_y = np.ascontiguousarray(lut[:, 0, 0])
        self._lut_c = np.ascontiguousarray(lut[:, 0, 1])
        self._ycc = np.empty((h // 2, w // 2, 3), np.uint8)
        self._flat = np.empty(h * w * 3 // 2, np.uint8)
        self._i420 = self._flat.reshape(h * 3 // 2, w)
        self._y = self._flat[: h * w].reshape(h, w)
        self._u = self._flat[h * w : h * w * 5 // 4].reshape(h // 2, w // 2)
        self._v = self._flat[h * w * 5 // 4 :].reshape(h // 2, w // 2)

    def __call__(self, fr: Any) -> NDArray[np.uint8]:
        """BGR pixels of the region of a decoded frame, shape (h, w, 3)."""
        cv2 = _cv2()
        x0, y0, x1, y1 = self.roi
        W, H = fr.width, fr.height
        if x1 > W or y1 > H:
            msg = f"region {self.roi} is outside the {W}x{H} frame"
            raise DataFileError(msg)
        if fr.format.name in ("yuv420p", "yuvj420p") and self.half:
            hh, hw = self._ycc.shape[:2]
            y = cv2.resize(
                _plane(fr, 0, H, W)[y0:y1, x0:x1],
                (hw, hh),
                interpolation=cv2.INTER_AREA,
            )
            cr = _plane(fr, 2, H // 2, W // 2)[y0 // 2 : y1 // 2, x0 // 2 : x1 // 2]
            cb = _plane(fr, 1, H // 2, W // 2)[y0 // 2 : y1 // 2, x0 // 2 : x1 // 2]
            if fr.format.name == "yuvj420p":
                # cv2.merge is several times slower on strided views than on copies
                cr, cb = np.ascontiguousarray(cr), np.ascontiguousarray(cb)
            else:
                # the range expansion per plane (single-channel tables are several
                # times cheaper than one three-channel table on the merged image)
                y = cv2.LUT(y, self._lut_y)
                cr = cv2.LUT(cr, self._lut_c)
                cb = cv2.LUT(cb, self._lut_c)
            ycc = cv2.merge([y, cr, cb])
            return np.asarray(cv2.cvtColor(ycc, cv2.COLOR_YCrCb2BGR))
        if fr.format.name in ("yuv420p", "yuvj420p"):
            self._y[:] = _plane(fr, 0, H, W)[y0:y1, x0:x1]
            self._u[:] = _plane(fr, 1, H // 2, W // 2)[
                y0 // 2 : y1 // 2, x0 // 2 : x1 // 2
            ]
            self._v[:] = _plane(fr, 2, H // 2, W // 2)[
                y0 // 2 : y1 // 2, x0 // 2 : x1 // 2
            ]
            return np.asarray(cv2.cvtColor(self._i420, cv2.COLOR_YUV2BGR_I420))
        bgr = np.ascontiguousarray(fr.to_ndarray(format="bgr24")[y0:y1, x0:x1])
        if self.half:
            bgr = cv2.resize(
                bgr,
                (bgr.shape[1] // 2, bgr.shape[0] // 2),
                interpolation=cv2.INTER_AREA,
            )
        return np.asarray(bgr)


def iter_gray_frames(
    path: str | Path, *, max_frames: int | None = None
) -> Iterator[tuple[float, NDArray[np.uint8]]]:
    """Yield ``(t, gray)`` for each frame: time [s] and the luma plane, shape (H, W)."""
    for t, fr in iter_frames(path, max_frames=max_frames):
        yield t, frame_gray(fr)


def _frame_time(fr: Any, path: str | Path, n: int) -> float:
    pts, tb = fr.pts, fr.time_base  # each read of time_base builds a Fraction
    if pts is None or tb is None:
        msg = f"{path}: frame {n} has no timestamp (pts); cannot place it in time"
        raise DataFileError(msg)
    return float(pts * tb.numerator / tb.denominator)  # no Fraction arithmetic


def iter_roi_frames(
    path: str | Path,
    roi: tuple[int, int, int, int],
    *,
    max_frames: int | None = None,
) -> Iterator[tuple[float, NDArray[np.uint8]]]:
    """Yield ``(t, bgr_roi)``: frame time [s] and the BGR pixels of a region.

    Parameters
    ----------
    path : str or Path
        Video file.
    roi : tuple of int
        ``(x0, y0, x1, y1)`` [px], half-open; it is enlarged to even coordinates.
    max_frames : int, optional
        Stop after this many frames.

    Yields
    ------
    t : float
        Presentation time of the frame [s].
    bgr : ndarray, shape (y1 - y0, x1 - x0, 3), uint8
        The region, possibly one pixel larger on each side to reach even coordinates.
    """
    conv = RoiConverter(roi)
    for t, fr in iter_frames(path, max_frames=max_frames):
        yield t, conv(fr)


@dataclass(frozen=True)
class AudioTrack:
    """Mono audio of a video file.

    Attributes
    ----------
    samples : ndarray, shape (n,)
        Mono samples (mean of the channels), float64.
    fs : int
        Sample rate [Hz].
    t0 : float
        Time of the first sample on the file's timeline [s] (``pts * time_base``).
    """

    samples: NDArray[np.float64]
    fs: int
    t0: float


def read_audio(path: str | Path, *, max_duration: float | None = None) -> AudioTrack:
    """Decode the first audio stream of a video to mono float samples.

    Samples are placed by their packet timestamps, so a gap in the stream becomes
    silence rather than a time shift.

    Raises
    ------
    DataFileError
        If the file has no audio track or the audio is empty.
    """
    with _open(path) as c:
        if not c.streams.audio:
            msg = f"{path} has no audio track; audio synchronisation needs one in both videos"
            raise DataFileError(msg)
        st = c.streams.audio[0]
        fs = int(st.rate or 0)
        chunks: list[NDArray[np.float64]] = []
        starts: list[int] = []
        t0: float | None = None
        for fr in c.decode(st):
            a = fr.to_ndarray()
            if a.dtype.kind in "iu":
                a = a.astype(np.float64) / float(np.iinfo(a.dtype).max)
            a = np.asarray(a, dtype=np.float64)
            if fr.format.is_planar:
                mono = a.mean(axis=0)
            else:
                mono = a.reshape(-1, len(fr.layout.channels)).mean(axis=1)
            fs = int(fr.sample_rate)
            pts, tb = fr.pts, fr.time_base
            if pts is not None and tb is not None:
                # int / int is correctly rounded, as float(Fraction) is: the same value
                t = pts * tb.numerator / tb.denominator
            else:
                t = (t0 or 0.0) + sum(len(x) for x in chunks) / fs
            if t0 is None:
                t0 = t
            starts.append(round((t - t0) * fs))
            chunks.append(mono)
            if max_duration is not None and (t - t0) > max_duration:
                break
    if not chunks or t0 is None or fs <= 0:
        msg = f"{path}: the audio track is empty"
        raise DataFileError(msg)
    n = max(s + len(x) for s, x in zip(starts, chunks, strict=True))
    out = np.zeros(n)
    for s, x in zip(starts, chunks, strict=True):
        out[s : s + len(x)] = x
    return AudioTrack(out, fs, t0)
