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
    "FrameCrop",
    "RoiConverter",
    "frame_gray",
    "iter_frames",
    "VideoInfo",
    "iter_gray_frames",
    "iter_roi_frames",
    "probe_video",
    "read_audio",
]


#: FFmpeg threading of the video decoder (frame and slice threads; FFmpeg picks the
#: thread count). ``benchmarks/vision.py`` decodes with the same setting.
DECODER_THREAD_TYPE = "AUTO"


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
    return _plane_of(frame.planes[i], h, w)


def _plane_of(pl: Any, h: int, w: int) -> NDArray[np.uint8]:
    """Return a (h, w) view of one plane of a decoded frame (``frame.planes[i]``)."""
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
        vs.thread_type = DECODER_THREAD_TYPE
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
        self._pix_key: tuple[Any, tuple[int, int, int], Any] | None = None
        #: ``(rows, columns)`` of the converted region.
        self.shape = (h // 2, w // 2) if self.half else (h, w)

    def _check(self, fr: Any) -> None:
        x0, y0, x1, y1 = self.roi
        W, H = fr.width, fr.height
        if x1 > W or y1 > H:
            msg = f"region {self.roi} is outside the {W}x{H} frame"
            raise DataFileError(msg)

    def _half_ycc(
        self, fr: Any, r0: int, r1: int, c0: int, c1: int
    ) -> NDArray[np.uint8]:
        """Full-range YCrCb of the half-resolution region's rows r0:r1, columns c0:c1."""
        cv2 = _cv2()
        x0, y0 = self.roi[:2]
        W, H = fr.width, fr.height
        planes = fr.planes  # each read of .planes builds the plane objects again
        y = cv2.resize(
            _plane_of(planes[0], H, W)[
                y0 + 2 * r0 : y0 + 2 * r1, x0 + 2 * c0 : x0 + 2 * c1
            ],
            (c1 - c0, r1 - r0),
            interpolation=cv2.INTER_AREA,
        )
        ry, rx = y0 // 2, x0 // 2
        cr = _plane_of(planes[2], H // 2, W // 2)[ry + r0 : ry + r1, rx + c0 : rx + c1]
        cb = _plane_of(planes[1], H // 2, W // 2)[ry + r0 : ry + r1, rx + c0 : rx + c1]
        if fr.format.name == "yuvj420p":
            # cv2.merge is several times slower on strided views than on copies
            cr, cb = np.ascontiguousarray(cr), np.ascontiguousarray(cb)
        else:
            # the range expansion per plane (single-channel tables are several
            # times cheaper than one three-channel table on the merged image)
            y = cv2.LUT(y, self._lut_y)
            cr = cv2.LUT(cr, self._lut_c)
            cb = cv2.LUT(cb, self._lut_c)
        return np.asarray(cv2.merge([y, cr, cb]))

    def converts_parts(self, fr: Any) -> bool:
        """Whether :meth:`block` and :meth:`pixels` convert only part of this frame.

        True at half resolution on 4:2:0 frames; otherwise they convert the whole
        region and slice it.
        """
        return self.half and fr.format.name in ("yuv420p", "yuvj420p")

    def block(self, fr: Any, r0: int, c0: int, c1: int) -> NDArray[np.uint8]:
        """BGR pixels of the region's rows ``r0:`` and columns ``c0:c1``.

        The same values as ``self(fr)[r0:, c0:c1]``, shape ``(h - r0, c1 - c0, 3)``
        (region pixels, at half resolution if :attr:`half`), for a fraction of the
        work when the block is small: on 4:2:0 frames at half resolution each output
        pixel depends only on its own 2x2 luma block and chroma sample.
        """
        if self.converts_parts(fr):
            cv2 = _cv2()
            self._check(fr)
            hh = self._ycc.shape[0]
            ycc = self._half_ycc(fr, r0, hh, c0, c1)
            return np.asarray(cv2.cvtColor(ycc, cv2.COLOR_YCrCb2BGR))
        return np.asarray(self(fr)[r0:, c0:c1])

    def pixels(self, fr: Any, index: NDArray[np.intp]) -> NDArray[np.uint8]:
        """BGR of the region pixels at flat indices ``index``, shape (n, 3).

        The same values as ``self(fr).reshape(-1, 3)[index]``; at half resolution on
        4:2:0 frames only those pixels are converted.
        """
        if not self.converts_parts(fr):
            return np.asarray(self(fr).reshape(-1, 3)[index])
        cv2 = _cv2()
        self._check(fr)
        planes = fr.planes  # each read of .planes builds the plane objects again
        sizes = (planes[0].line_size, planes[1].line_size, planes[2].line_size)
        key = self._pix_key
        if key is None or key[0] is not index or key[1] != sizes:
            # flat offsets into the planes' buffers: the 2x2 luma blocks side by side
            # in a (2, 2n) strip, the chroma samples in (1, n)
            hw = self._ycc.shape[1]
            i, j = np.divmod(np.asarray(index, np.intp), hw)
            x0, y0 = self.roi[:2]
            yr = (y0 + 2 * i)[None, :, None] + np.arange(2)[:, None, None]
            yc = (x0 + 2 * j)[None, :, None] + np.arange(2)[None, None, :]
            y_at = (yr * sizes[0] + yc).reshape(2, -1)
            cb_at = ((y0 // 2 + i) * sizes[1] + x0 // 2 + j)[None, :]
            cr_at = ((y0 // 2 + i) * sizes[2] + x0 // 2 + j)[None, :]
            key = (index, sizes, (y_at, cb_at, cr_at))
            self._pix_key = key
        y_at, cb_at, cr_at = key[2]
        ys = np.frombuffer(planes[0], np.uint8).take(y_at)
        y = cv2.resize(ys, (cb_at.shape[1], 1), interpolation=cv2.INTER_AREA)
        cr = np.frombuffer(planes[2], np.uint8).take(cr_at)
        cb = np.frombuffer(planes[1], np.uint8).take(cb_at)
        if fr.format.name != "yuvj420p":
            y = cv2.LUT(y, self._lut_y)
            cr = cv2.LUT(cr, self._lut_c)
            cb = cv2.LUT(cb, self._lut_c)
        ycc = cv2.merge([y, cr, cb])
        return np.asarray(cv2.cvtColor(ycc, cv2.COLOR_YCrCb2BGR)).reshape(-1, 3)

    def crop(self, fr: Any) -> FrameCrop:
        """Return the region of a frame, converted on demand (see :class:`FrameCrop`)."""
        return FrameCrop(self, fr)

    def __call__(self, fr: Any) -> NDArray[np.uint8]:
        """BGR pixels of the region of a decoded frame, shape (h, w, 3)."""
        cv2 = _cv2()
        x0, y0, x1, y1 = self.roi
        W, H = fr.width, fr.height
        self._check(fr)
        if fr.format.name in ("yuv420p", "yuvj420p") and self.half:
            hh, hw = self._ycc.shape[:2]
            ycc = self._half_ycc(fr, 0, hh, 0, hw)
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


class FrameCrop:
    """The region of one decoded frame, converted to BGR on demand.

    A :class:`~sloshlab.vision.segment.CropSource`: :meth:`block` and :meth:`pixels`
    return the same values as slicing ``converter(frame)``, converting only what is
    asked for.

    Attributes
    ----------
    height, width : int
        Size of the converted region [region pixels].
    """

    __slots__ = ("_conv", "_fr", "_whole", "height", "width")

    def __init__(self, converter: RoiConverter, fr: Any) -> None:
        self._conv, self._fr = converter, fr
        self.height, self.width = converter.shape
        # the whole region, converted once, where no part can be converted alone
        self._whole = None if converter.converts_parts(fr) else converter(fr)

    def block(self, r0: int, c0: int, c1: int) -> NDArray[np.uint8]:
        """BGR of the region's rows ``r0:`` and columns ``c0:c1``."""
        if self._whole is not None:
            return np.asarray(self._whole[r0:, c0:c1])
        return self._conv.block(self._fr, r0, c0, c1)

    def pixels(self, index: NDArray[np.intp]) -> NDArray[np.uint8]:
        """BGR of the region pixels at flat indices ``index``, shape (n, 3)."""
        if self._whole is not None:
            return np.asarray(self._whole.reshape(-1, 3)[index])
        return self._conv.pixels(self._fr, index)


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


#: numpy types of FFmpeg's planar float sample formats.
_PLANAR_FLOAT: dict[str, type[np.floating[Any]]] = {
    "fltp": np.float32,
    "dblp": np.float64,
}


def _mono(fr: Any) -> NDArray[np.float64]:
    """Mono samples of one audio frame (the mean of its channels), float64."""
    a = fr.to_ndarray()
    if a.dtype.kind in "iu":
        a = a.astype(np.float64) / float(np.iinfo(a.dtype).max)
    a = np.asarray(a, dtype=np.float64)
    if fr.format.is_planar:
        return np.asarray(a.mean(axis=0), dtype=np.float64)
    return np.asarray(
        a.reshape(-1, len(fr.layout.channels)).mean(axis=1), dtype=np.float64
    )


def _mix_planar(planar: list[list[NDArray[Any]]]) -> list[NDArray[np.float64]]:
    """Mono chunks (the mean of the channels, float64) of planar frames."""
    return [
        np.asarray(np.asarray(np.array(ch), np.float64).mean(axis=0), np.float64)
        for ch in planar
    ]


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
        # planar float frames: the channels' samples, converted and mixed at the end
        # (the same values: each sample's channel mean does not depend on the frame)
        planar: list[list[NDArray[Any]]] = []
        chunks: list[NDArray[np.float64]] = []  # mono, frames of other formats
        lengths: list[int] = []
        starts: list[int] = []
        t0: float | None = None
        for fr in c.decode(st):
            dtype = _PLANAR_FLOAT.get(fr.format.name)
            n = int(fr.samples)
            if dtype is not None and not chunks:
                planar.append([np.frombuffer(p, dtype, count=n) for p in fr.planes])
            else:
                if planar:  # a change of format: mix what came before
                    chunks.extend(_mix_planar(planar))
                    planar.clear()
                chunks.append(_mono(fr))
            fs = int(fr.sample_rate)
            pts, tb = fr.pts, fr.time_base
            if pts is not None and tb is not None:
                # int / int is correctly rounded, as float(Fraction) is: the same value
                t = pts * tb.numerator / tb.denominator
            else:
                t = (t0 or 0.0) + sum(lengths) / fs
            if t0 is None:
                t0 = t
            starts.append(round((t - t0) * fs))
            lengths.append(n)
            if max_duration is not None and (t - t0) > max_duration:
                break
    if not lengths or t0 is None or fs <= 0:
        msg = f"{path}: the audio track is empty"
        raise DataFileError(msg)
    if planar:  # then no frame of another format came (chunks is empty)
        mono = np.array(
            [np.concatenate(ch) for ch in zip(*planar, strict=True)], np.float64
        ).mean(axis=0)
        if all(
            s == e for s, e in zip(starts, np.cumsum([0, *lengths[:-1]]), strict=True)
        ):
            # frames back to back (the usual case): the samples in order
            return AudioTrack(np.asarray(mono, np.float64), fs, t0)
        chunks = np.split(mono, np.cumsum(lengths[:-1]))
    n = max(s + k for s, k in zip(starts, lengths, strict=True))
    out = np.zeros(n)
    for s, x in zip(starts, chunks, strict=True):
        out[s : s + len(x)] = x
    return AudioTrack(out, fs, t0)
