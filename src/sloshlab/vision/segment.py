"""Liquid segmentation in a container crop: lighting normalisation, HSV, largest blob.

Per frame (a BGR crop around the container):

1. **Lighting normalisation.** The median colour of a *reference region* (backdrop
   pixels next to the container, which never hold liquid) is mapped to neutral grey 200
   by a per-channel gain. A light that dims or changes colour as the robot moves scales
   every pixel's channels alike (to first order), so this cancels it; the thesis'
   fixed thresholds did not, and failed on its slow Lemniscate test.
2. **HSV in-range** with thresholds *calibrated from frames at rest* (see
   :func:`calibrate_thresholds`), not hard-coded. If the hue range wraps around 0/180 (a
   red dye), the hue is first rotated so that the liquid's hue sits at 90.
3. **Largest connected blob** (8-connectivity), as in the thesis, or (faster, the
   default of the measurement) the liquid connected upwards to seed rows that are liquid
   at all times.
4. **Upper edge**: per column the first blob row from the top, refined to a sub-pixel row
   where the saturation crosses the threshold; and the thesis' "highest liquid pixel".

With seeds, a frame given as a :class:`CropSource` (a decoded frame's crop converted on
demand) is segmented on the seed columns and, first, on a band of rows below the
previous frame's edge only (:meth:`LiquidSegmenter.segment`); the result is the same as
on the whole crop.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import CalibrationError, ConfigError

__all__ = [
    "FrameEdges",
    "HsvThresholds",
    "LiquidSegmenter",
    "THESIS_THRESHOLDS",
    "CropSource",
    "calibrate_thresholds",
]

#: Neutral grey the reference region is mapped to.
REFERENCE_GREY = 200.0


#: Rows above and below the first liquid row over which the profile edge is summed.
PROFILE_ROWS = (3, 3)

#: Crop rows above the previous frame's highest liquid row from which a frame is
#: segmented first (see :meth:`LiquidSegmenter.segment`).
BAND_ROWS = 16

#: Rows over which the closing (5x1 dilation then erosion) reaches.
_CLOSE_REACH = 4


@functools.cache
def _cv2() -> Any:
    # cached: an import lookup per call cost ~0.1 ms, several calls per frame
    return require("cv2", extra="vision", purpose="sloshlab.vision.segment")


def srgb_to_linear(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Decode sRGB-encoded grey levels (0..255) to linear light on the same scale."""
    v = np.asarray(values, dtype=np.float64) / 255.0
    lin = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    return np.asarray(255.0 * lin, dtype=np.float64)


#: Decoding table of :func:`srgb_to_linear` for uint8 grey levels.
_SRGB_LUT = srgb_to_linear(np.arange(256, dtype=np.float64))


def _chroma(bgr: NDArray[np.float64]) -> NDArray[np.float64]:
    """Colour minus its grey component (mean of the channels), shape (..., 3)."""
    return np.asarray(bgr - bgr.mean(axis=-1, keepdims=True), dtype=np.float64)


@dataclass(frozen=True)
class HsvThresholds:
    """HSV thresholds on OpenCV's scale (H 0..179, S and V 0..255).

    Parameters
    ----------
    hue_center : float
        Hue of the liquid.
    hue_halfwidth : float
        Accepted hue distance from ``hue_center`` (circular).
    s_min : float
        Minimum saturation; also the level of the sub-pixel edge.
    v_min : float
        Minimum value (brightness).
    normalize : bool
        Whether frames are lighting-normalised before thresholding.
    background_bgr, liquid_bgr : tuple of float, optional
        Median lighting-normalised BGR colour of the backdrop and of the deep liquid at
        rest. When both are given, the sub-pixel edge is the *profile* edge (see
        :class:`LiquidSegmenter`); otherwise the row where the saturation crosses
        ``s_min``.
    transfer : {"srgb", "linear"}
        How the video encodes light, for the profile edge: ``"srgb"`` (cameras, H.264
        video: decoded to linear light first) or ``"linear"`` (values proportional to
        the light, e.g. :mod:`sloshlab.vision.synthetic`).
    """

    hue_center: float
    hue_halfwidth: float
    s_min: float
    v_min: float = 0.0
    normalize: bool = True
    background_bgr: tuple[float, float, float] | None = None
    liquid_bgr: tuple[float, float, float] | None = None
    transfer: Literal["srgb", "linear"] = "srgb"

    def __post_init__(self) -> None:
        if not (0 <= self.hue_center < 180 and 0 < self.hue_halfwidth <= 90):
            msg = (
                f"hue_center must be in [0, 180) and hue_halfwidth in (0, 90], got "
                f"{self.hue_center}, {self.hue_halfwidth}"
            )
            raise ConfigError(msg)
        if not (0 <= self.s_min <= 255 and 0 <= self.v_min <= 255):
            msg = f"s_min and v_min must be in [0, 255], got {self.s_min}, {self.v_min}"
            raise ConfigError(msg)
        if (self.background_bgr is None) != (self.liquid_bgr is None):
            msg = "background_bgr and liquid_bgr must be given together"
            raise ConfigError(msg)
        if self.transfer not in ("srgb", "linear"):
            msg = f"transfer must be 'srgb' or 'linear', got {self.transfer!r}"
            raise ConfigError(msg)
        if self.background_bgr is not None and self.liquid_bgr is not None:
            d = _chroma(np.asarray(self.liquid_bgr, float)) - _chroma(
                np.asarray(self.background_bgr, float)
            )
            if not np.all(np.isfinite(d)) or float(d @ d) < 25.0:
                msg = (
                    f"liquid colour {self.liquid_bgr} and backdrop colour "
                    f"{self.background_bgr} differ by less than 5 grey levels in chroma"
                )
                raise ConfigError(msg)

    @property
    def edge_model(self) -> Literal["profile", "threshold"]:
        """Sub-pixel edge rule: ``"profile"`` or ``"threshold"`` (see the class)."""
        return "threshold" if self.liquid_bgr is None else "profile"

    @classmethod
    def from_ranges(
        cls,
        hue: tuple[float, float],
        saturation: tuple[float, float] = (0, 255),
        value: tuple[float, float] = (0, 255),
        *,
        normalize: bool = False,
    ) -> HsvThresholds:
        """Thresholds from thesis-style ranges ``H in [h0, h1]``, ``S >= s0``, ``V >= v0``."""
        return cls(
            (hue[0] + hue[1]) / 2.0,
            (hue[1] - hue[0]) / 2.0,
            float(saturation[0]),
            float(value[0]),
            normalize,
        )


#: The lab's fixed thresholds (Sloshing_Detection.m: H in [88, 120], S in [50, 255],
#: V in [0, 255] on OpenCV's scale), without lighting normalisation.
THESIS_THRESHOLDS = HsvThresholds.from_ranges(
    (88, 120), (50, 255), (0, 255), normalize=False
)


@dataclass(frozen=True)
class FrameEdges:
    """Segmentation result of one frame.

    Attributes
    ----------
    edge_rows : ndarray, shape (n_cols,), float32
        Sub-pixel row of the liquid's upper edge per crop column, in full-frame pixel
        coordinates; NaN where the column holds no liquid. Column ``j`` is at full-frame
        ``u = x0 + step j + (step - 1) / 2``.
    top : tuple of float
        ``(u, v)`` full-frame pixel of the highest liquid pixel (thesis method); NaN if none.
    area : int
        Pixel count of the largest blob.
    """

    edge_rows: NDArray[np.float32]
    top: tuple[float, float]
    area: int


class LiquidSegmenter:
    """Segment the liquid in crops of one camera.

    Parameters
    ----------
    thresholds : HsvThresholds
        From :func:`calibrate_thresholds` (or :data:`THESIS_THRESHOLDS`).
    origin : tuple of int
        ``(x0, y0)`` full-frame pixel of the crop's top-left corner.
    reference : ndarray of bool, shape (h, w), optional
        Backdrop pixels of the crop used for lighting normalisation (required when
        ``thresholds.normalize``).
    seeds : ndarray of bool, shape (w,), optional
        Columns whose bottom crop row is liquid at all times (below any surface). If
        given, the liquid is the part of each such column connected upwards to its bottom
        row (after bridging holes of up to 3 px), which rejects reflections and spurious
        blobs like the largest-blob rule but costs a fraction of a connected-component
        labelling; the thesis' highest pixel is then the highest of these columns. Without
        seeds, the largest 8-connected blob is used (the thesis' rule).
    step : int, optional
        Crop pixel pitch in full-frame pixels (2 for crops at half resolution, see
        :class:`~sloshlab.vision.video.RoiConverter`); crop pixel ``(i, j)`` is centred
        on full-frame ``(x0 + step j + (step - 1) / 2, y0 + step i + (step - 1) / 2)``.
    """

    def __init__(
        self,
        thresholds: HsvThresholds,
        origin: tuple[int, int],
        reference: NDArray[np.bool_] | None = None,
        seeds: NDArray[np.bool_] | None = None,
        *,
        step: int = 1,
    ) -> None:
        self.step = int(step)
        self._seeds = None if seeds is None else np.asarray(seeds, bool)
        # the span of the seed columns, half-open (empty: no seed)
        self._span = (0, 0)
        if self._seeds is not None and self._seeds.any():
            idx = np.flatnonzero(self._seeds)
            self._span = (int(idx[0]), int(idx[-1]) + 1)
        if thresholds.normalize and (reference is None or int(reference.sum()) < 10):
            msg = (
                "lighting normalisation needs a reference region of at least 10 pixels"
            )
            raise ConfigError(msg)
        self.thresholds = thresholds
        self.origin = (int(origin[0]), int(origin[1]))
        self._close: NDArray[np.uint8] | None = None
        self._last_top: int | None = None  # previous frame's highest liquid row
        self._ref_idx = None if reference is None else np.flatnonzero(reference.ravel())
        if self._ref_idx is not None and self._ref_idx.size > 512:
            # an evenly spread subset is enough for a median, and 5x cheaper
            pick = np.linspace(0, self._ref_idx.size - 1, 512).round().astype(np.int64)
            self._ref_idx = self._ref_idx[pick]
        shift = (np.arange(256) - thresholds.hue_center + 90.0) % 180.0
        lut = np.empty((256, 1, 3), np.uint8)
        lut[:, 0, 0] = np.where(np.arange(256) < 180, np.round(shift), 0).astype(
            np.uint8
        )
        lut[:, 0, 1] = np.arange(256)
        lut[:, 0, 2] = np.arange(256)
        self._lut = lut
        hw = thresholds.hue_halfwidth
        lo, hi = thresholds.hue_center - hw, thresholds.hue_center + hw
        # rotate the hue only when the range wraps around 0/180 (a red dye)
        self._rotate = lo < 0 or hi > 179
        if self._rotate:
            lo, hi = max(0.0, 90 - hw), min(179.0, 90 + hw)
        self._lo = np.array([lo, thresholds.s_min, thresholds.v_min])
        self._hi = np.array([hi, 255.0, 255.0])
        self._profile: tuple[NDArray[np.float64], float] | None = None
        self._linear = False
        if thresholds.background_bgr is not None and thresholds.liquid_bgr is not None:
            bg_c = np.asarray(thresholds.background_bgr, float)
            lq_c = np.asarray(thresholds.liquid_bgr, float)
            self._linear = thresholds.transfer == "srgb"
            if self._linear:
                bg_c, lq_c = srgb_to_linear(bg_c), srgb_to_linear(lq_c)
            bg = _chroma(bg_c)
            dl = _chroma(lq_c) - bg
            # f = (chroma(c) - chroma(bg)) . dl / |dl|^2 = c . k - k0 (chroma is linear)
            k = _chroma(dl) / float(dl @ dl)
            self._profile = (k, float(bg @ k))

    def _profile_edge(
        self,
        norm: NDArray[np.uint8],
        rows: NDArray[np.intp],
        cols: NDArray[np.intp],
        offset: int = 0,
    ) -> NDArray[np.float64]:
        """Sub-pixel edge row (crop rows) from the colour profile around ``rows``.

        ``norm`` holds the crop's rows from ``offset`` down, ``rows`` are its rows; the
        result is in the crop's rows.

        Each pixel's colour is decoded to linear light (``transfer="srgb"``), where a
        pixel that sees both is the mixture of backdrop and liquid. Its liquid fraction
        ``f`` is its chroma's projection on the liquid's
        chroma relative to the backdrop, clipped to [0, 1]; chroma (the colour minus its
        grey) is linear in the mixture of backdrop and liquid in a pixel, and blind to a
        change of brightness. The edge is ``r_a - 1/2 + sum_k (1 - f_k)`` over the rows
        ``r_a..r_b`` around the first liquid row: the position of a step that holds the
        same amount of backdrop, whatever the blur or the sub-pixel phase. For
        Beer-Lambert absorption the step sits where the ray's path in the liquid is the
        mean free path of the chroma, ``1 / mu`` (see :mod:`sloshlab.vision.edge_model`).
        """
        assert self._profile is not None
        k, k0 = self._profile
        h = norm.shape[0]
        up, down = PROFILE_ROWS
        off = np.arange(-up, down + 1)
        rr = rows[None, :] + off[:, None]  # (n_rows, n_cols)
        inside = (rr >= 0) & (rr < h)
        px = norm[np.clip(rr, 0, h - 1), cols[None, :]]
        px = _SRGB_LUT[px] if self._linear else px.astype(np.float64)
        f = np.clip(px @ k - k0, 0.0, 1.0)
        # rows outside the crop: backdrop above, liquid below
        f = np.where(inside, f, (rr >= h).astype(np.float64))
        return np.asarray(
            (rows + offset - up) - 0.5 + (1.0 - f).sum(axis=0), dtype=np.float64
        )

    def reference_color(self, roi: NDArray[np.uint8]) -> NDArray[np.float64]:
        """Median BGR colour of the reference region in a crop, shape (3,)."""
        if self._ref_idx is None:
            return np.full(3, np.nan)
        return self._median_color(roi.reshape(-1, 3)[self._ref_idx])

    @staticmethod
    def _median_color(px: NDArray[np.uint8]) -> NDArray[np.float64]:
        """Median of each channel of ``px``, shape (n, 3) -> (3,)."""
        # np.median(px, axis=0), bit for bit: the mean of the two middle values (the
        # middle one for an odd count), without np.median's per-call overhead
        n = px.shape[0]
        mid = n // 2
        if n == 0:
            return np.full(3, np.nan)
        if n % 2:
            part = np.partition(px, mid, axis=0)
            return np.asarray(part[mid], dtype=np.float64)
        part = np.partition(px, (mid - 1, mid), axis=0)
        mean = (part[mid - 1].astype(np.float64) + part[mid]) / 2.0
        return np.asarray(mean, dtype=np.float64)

    def normalized(self, roi: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Return the crop with the reference region mapped to grey (if normalising)."""
        if not self.thresholds.normalize:
            return roi
        cv2 = _cv2()
        ref = np.maximum(self.reference_color(roi), 1.0)
        return np.asarray(cv2.transform(roi, np.diag(REFERENCE_GREY / ref)))

    def hsv(self, roi: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Return the lighting-normalised HSV of a crop.

        The hue is rotated to put the liquid at 90 when its range wraps around 0/180.
        """
        return self._hsv(self.normalized(roi))

    def _hsv(self, norm: NDArray[np.uint8]) -> NDArray[np.uint8]:
        cv2 = _cv2()
        hsv = cv2.cvtColor(norm, cv2.COLOR_BGR2HSV)
        return np.asarray(cv2.LUT(hsv, self._lut) if self._rotate else hsv)

    def mask(
        self, roi: NDArray[np.uint8]
    ) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
        """Binary liquid mask (0/255) of a crop and its HSV image."""
        cv2 = _cv2()
        hsv = self.hsv(roi)
        return cv2.inRange(hsv, self._lo, self._hi), hsv

    def __call__(self, roi: NDArray[np.uint8]) -> FrameEdges:
        """Segment one crop (BGR uint8) and return its upper edge."""
        if self._seeds is not None:
            return self.segment(_ArrayCrop(roi))
        cv2 = _cv2()
        w = roi.shape[1]
        x0, y0 = self.origin
        norm = self.normalized(roi)
        hsv = self._hsv(norm)
        m = cv2.inRange(hsv, self._lo, self._hi)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        if n <= 1:
            return FrameEdges(np.full(w, np.nan, np.float32), (np.nan, np.nan), 0)
        k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        blob = labels == k
        has = blob.any(axis=0)
        r = blob.argmax(axis=0)
        cols = np.flatnonzero(has)
        rows = r[cols]
        area = int(stats[k, cv2.CC_STAT_AREA])
        return self._edges(norm, hsv, rows, cols, cols, 0, w, area)

    def segment(self, crop: CropSource) -> FrameEdges:
        """Segment one crop given by its source (seeded segmenters only).

        The same result as ``self(roi)`` for the crop ``roi`` that ``crop`` stands for,
        converting only the pixels the result depends on (see :class:`CropSource`).

        Only the seed columns' span is segmented: the colour conversions and the
        threshold work pixel by pixel, the closing column by column (a 5x1 kernel), so
        the other columns cannot change the result. Only the rows from
        :data:`BAND_ROWS` above the previous frame's highest liquid row down are
        segmented first; a column's edge there is exact when it lies at least 4 rows
        below the band's top (the closing reaches 4 rows). If any seeded column's edge
        lies higher, or none was found in the previous frame, the whole span is
        segmented, so the band changes the time taken, never the result.
        """
        if self._seeds is None:
            msg = "segment() needs a segmenter with seed columns"
            raise ConfigError(msg)
        w = self._seeds.size
        if crop.width != w:
            msg = f"seeds has {w} columns, the crop {crop.width}"
            raise ConfigError(msg)
        a, b = self._span
        if a == b:
            return FrameEdges(np.full(w, np.nan, np.float32), (np.nan, np.nan), 0)
        from sloshlab.vision._segment_kernel import (
            median_gains,
            seeded_runs,
            threshold_edges,
        )

        cv2 = _cv2()
        h = crop.height
        gains = None
        if self.thresholds.normalize and self._ref_idx is not None:
            gains = median_gains(crop.pixels(self._ref_idx), REFERENCE_GREY)
        r0 = 0 if self._last_top is None else max(self._last_top - BAND_ROWS, 0)
        if h - r0 < 2 * _CLOSE_REACH + 1:
            r0 = 0
        if self._close is None:
            self._close = np.ones((5, 1), np.uint8)
        seeds = self._seeds[a:b]
        local_buf = np.empty(b - a, np.intp)
        rows_buf = np.empty(b - a, np.int64)
        while True:
            part = crop.block(r0, a, b)
            norm = part if gains is None else np.asarray(cv2.transform(part, gains))
            hsv = self._hsv(norm)
            m = cv2.inRange(hsv, self._lo, self._hi)
            mc = cv2.morphologyEx(m, cv2.MORPH_CLOSE, self._close)
            # per seeded column whose bottom is liquid: the top row of the run
            # connected to the bottom (0: the whole column)
            n, top_b, col_sum, col_count, row_sum = seeded_runs(
                mc, seeds, local_buf, rows_buf
            )
            if n == 0:
                self._last_top = None
                return FrameEdges(np.full(w, np.nan, np.float32), (np.nan, np.nan), 0)
            if r0 == 0 or top_b > _CLOSE_REACH:
                break
            r0 = 0  # an edge near the band's top: segment the whole span
        local, rows_b = local_buf[:n], rows_buf[:n]
        top_row = top_b + r0
        self._last_top = top_row
        area = n * h - (row_sum + n * r0)
        x0, y0 = self.origin
        st = self.step
        c0 = 0.5 * (st - 1)
        if self._profile is not None:
            edge = np.full(w, np.nan, np.float32)
            sub = self._profile_edge(norm, rows_b, local, r0)
            edge[local + a] = y0 + st * sub + c0
        else:
            edge = np.full(w, np.nan, np.float32)
            thr = np.float32(self.thresholds.s_min)
            threshold_edges(hsv[..., 1], rows_b, local, r0, thr, y0, st, c0, a, edge)
        top_u = x0 + st * ((col_sum + col_count * a) / col_count) + c0
        top = (top_u, y0 + st * float(top_row) + c0)
        return FrameEdges(edge, top, area)

    def _edges(
        self,
        norm: NDArray[np.uint8],
        hsv: NDArray[np.uint8],
        rows_b: NDArray[np.int64],
        local: NDArray[np.intp],
        cols: NDArray[np.intp],
        r0: int,
        w: int,
        area: int,
    ) -> FrameEdges:
        """Return the frame's edges from the first liquid row ``rows_b`` of each column.

        ``norm`` and ``hsv`` hold the crop's rows from ``r0`` down and the columns
        ``local`` index them; ``cols`` are the crop's columns, ``rows_b + r0`` its rows.
        """
        x0, y0 = self.origin
        rows = rows_b + r0
        edge = np.full(w, np.nan, np.float32)
        if self._profile is not None:
            sub = self._profile_edge(norm, rows_b, local, r0)
        else:
            s = hsv[..., 1]
            thr = float(self.thresholds.s_min)
            above = np.maximum(rows - 1, 0)
            s1 = s[rows_b, local].astype(np.float32)
            s0 = s[above - r0, local].astype(np.float32)
            den = s1 - s0
            frac = np.where(den > 0, (thr - s0) / np.where(den > 0, den, 1.0), 0.5)
            sub = above + np.clip(frac, 0.0, 1.0) * (rows - above)
        st = self.step
        c0 = 0.5 * (st - 1)
        edge[cols] = y0 + st * sub + c0
        top_row = int(rows.min())
        top_cols = cols[rows == top_row]
        top = (x0 + st * float(top_cols.mean()) + c0, y0 + st * float(top_row) + c0)
        return FrameEdges(edge, top, area)


class CropSource(Protocol):
    """A crop whose pixels are converted on demand (see :meth:`LiquidSegmenter.segment`).

    ``block(r0, c0, c1)`` returns the crop's rows ``r0:`` and columns ``c0:c1`` (BGR
    uint8, shape ``(height - r0, c1 - c0, 3)``), ``pixels(index)`` the BGR of the crop
    pixels at flat indices ``index`` (shape ``(n, 3)``): the same values as slicing the
    whole converted crop.
    """

    @property
    def height(self) -> int:
        """Crop rows."""
        ...

    @property
    def width(self) -> int:
        """Crop columns."""
        ...

    def block(self, r0: int, c0: int, c1: int) -> NDArray[np.uint8]:
        """BGR of rows ``r0:``, columns ``c0:c1``."""
        ...

    def pixels(self, index: NDArray[np.intp]) -> NDArray[np.uint8]:
        """BGR of the pixels at flat indices ``index``, shape (n, 3)."""
        ...


class _ArrayCrop:
    """A :class:`CropSource` over a converted crop."""

    def __init__(self, roi: NDArray[np.uint8]) -> None:
        self._roi = roi
        self.height, self.width = int(roi.shape[0]), int(roi.shape[1])

    def block(self, r0: int, c0: int, c1: int) -> NDArray[np.uint8]:
        return self._roi[r0:, c0:c1]

    def pixels(self, index: NDArray[np.intp]) -> NDArray[np.uint8]:
        return self._roi.reshape(-1, 3)[index]


def calibrate_thresholds(
    rest_rois: list[NDArray[np.uint8]],
    liquid: NDArray[np.bool_],
    background: NDArray[np.bool_],
    reference: NDArray[np.bool_],
    *,
    source: str = "camera",
    edge: Literal["profile", "threshold"] = "profile",
    transfer: Literal["srgb", "linear"] = "srgb",
) -> HsvThresholds:
    """Calibrate HSV thresholds from crops of frames at rest.

    Parameters
    ----------
    rest_rois : list of ndarray, shape (h, w, 3), uint8
        BGR crops of frames with the liquid at rest.
    liquid : ndarray of bool, shape (h, w)
        Pixels that must be liquid at rest (from the container geometry).
    background : ndarray of bool, shape (h, w)
        Pixels that must not be liquid at rest.
    reference : ndarray of bool, shape (h, w)
        Backdrop pixels for lighting normalisation.
    source : str
        Name used in error messages.
    edge : {"profile", "threshold"}
        Sub-pixel edge rule the thresholds select: ``"profile"`` (default) also stores
        the backdrop's and the liquid's median colours, ``"threshold"`` does not (the
        saturation crossing of ``s_min``).
    transfer : {"srgb", "linear"}
        The video's transfer function (see :class:`HsvThresholds`).

    Returns
    -------
    HsvThresholds
        Hue centre and half-width from the liquid's hue spread (2nd-98th percentile plus
        a margin), ``s_min`` at 30 % of the way from the background's to the liquid's median
        saturation (an edge close to the contact line), ``v_min`` a quarter of the liquid's 5th-percentile value.

    Raises
    ------
    CalibrationError
        If the masks are empty or the liquid is not distinguishable from the background
        (no dye, wrong container position in ``setup.yaml``, wrong camera).
    """
    from sloshlab.vision._segment_kernel import median_color

    cv2 = _cv2()
    if not rest_rois:
        msg = f"{source}: no rest frames to calibrate the segmentation"
        raise CalibrationError(msg)
    if liquid.sum() < 20 or background.sum() < 20:
        msg = (
            f"{source}: the container as placed by setup.yaml covers too few pixels "
            f"({int(liquid.sum())} liquid, {int(background.sum())} background) in the crop"
        )
        raise CalibrationError(msg)
    probe = LiquidSegmenter(
        HsvThresholds(90.0, 90.0, 0.0, 0.0, True), (0, 0), reference
    )
    hs, ss, vs, sb = [], [], [], []
    col_liq, col_bg = [], []
    for roi in rest_rois:
        norm = probe.normalized(roi)
        # np.median(..., axis=0), the same values
        col_liq.append(median_color(norm[liquid]))
        col_bg.append(median_color(norm[background]))
        hsv = cv2.cvtColor(norm, cv2.COLOR_BGR2HSV)
        hs.append(hsv[..., 0][liquid])
        ss.append(hsv[..., 1][liquid])
        vs.append(hsv[..., 2][liquid])
        sb.append(hsv[..., 1][background])
    h = np.concatenate(hs).astype(np.float64)
    s_liq = np.concatenate(ss).astype(np.float64)
    v_liq = np.concatenate(vs).astype(np.float64)
    s_bg = np.concatenate(sb).astype(np.float64)
    # circular hue statistics (OpenCV hue: 180 units per turn)
    ang = h * (2 * np.pi / 180.0)
    center = (
        np.degrees(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean())) / 2.0
    ) % 180.0
    dev = (h - center + 90.0) % 180.0 - 90.0
    lo, hi = np.percentile(dev, [2, 98])
    halfwidth = float(min(90.0, max(abs(lo), abs(hi)) + 10.0))
    med_liq, med_bg = float(np.median(s_liq)), float(np.median(s_bg))
    p99_bg = float(np.percentile(s_bg, 99))
    if med_liq - p99_bg < 30:
        msg = (
            f"{source}: container not found: the liquid is not distinguishable from the "
            "backdrop at rest "
            f"(median saturation {med_liq:.0f} in the liquid vs 99th percentile "
            f"{p99_bg:.0f} in the background); is the liquid dyed, and is the container "
            "where setup.yaml says?"
        )
        raise CalibrationError(msg)
    s_min = max(med_bg + 0.3 * (med_liq - med_bg), p99_bg + 10.0)
    v_min = 0.25 * float(np.percentile(v_liq, 5))
    liq_c = np.median(np.array(col_liq), axis=0)
    bg_c = np.median(np.array(col_bg), axis=0)
    profile = edge == "profile"
    return HsvThresholds(
        float(center),
        halfwidth,
        float(s_min),
        float(v_min),
        True,
        (float(bg_c[0]), float(bg_c[1]), float(bg_c[2])) if profile else None,
        (float(liq_c[0]), float(liq_c[1]), float(liq_c[2])) if profile else None,
        transfer,
    )
