"""Segmentation: calibrated thresholds, sub-pixel edge, lighting robustness."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytestmark = pytest.mark.vision

H, W = 120, 100
EDGE = 47.3  # true upper edge of the liquid [row], between pixel centres 47 and 48


def _crop(
    gain: tuple[float, float, float] = (1.0, 1.0, 1.0), seed: int = 0
) -> np.ndarray:
    """White backdrop, a blue liquid from row EDGE down, columns 30..70; BGR float."""
    rng = np.random.default_rng(seed)
    img = np.full((H, W, 3), 225.0)
    liquid = np.array([190.0, 60.0, 15.0])
    rows = np.arange(H)[:, None]
    # coverage of each pixel row [r - 0.5, r + 0.5] by the liquid below EDGE
    cover = np.clip(rows + 0.5 - EDGE, 0.0, 1.0)
    cols = slice(30, 71)
    img[:, cols] = img[:, cols] * (1 - cover[..., None]) + liquid * cover[..., None]
    img = img * np.asarray(gain)[None, None, :] + rng.normal(0, 1.0, img.shape)
    out: np.ndarray = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    return out


def _masks() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    liquid = np.zeros((H, W), bool)
    liquid[60:110, 34:67] = True
    background = np.zeros((H, W), bool)
    background[:40] = True
    background[:, :20] = True
    reference = np.zeros((H, W), bool)
    reference[20:45, :15] = True
    reference[20:45, -15:] = True
    return liquid, background, reference


def test_calibrated_thresholds_find_the_dye_and_a_subpixel_edge() -> None:
    from sloshlab.vision.segment import LiquidSegmenter, calibrate_thresholds

    liquid, background, reference = _masks()
    rest = [_crop(seed=s) for s in range(5)]
    thr = calibrate_thresholds(rest, liquid, background, reference)
    # OpenCV hue of BGR (190, 60, 15): 240 deg - 60 * (60 - 15) / (190 - 15) = 224.6 deg
    assert abs(thr.hue_center - 224.57 / 2) < 2.0
    seg = LiquidSegmenter(thr, (0, 0), reference)
    fe = seg(_crop(seed=9))
    assert fe.area > 40 * 60
    rows = fe.edge_rows[32:69]
    # the edge at the s_min crossing of a linear coverage ramp lies within a pixel of EDGE
    assert np.all(np.abs(rows - EDGE) < 1.0)
    assert np.isnan(fe.edge_rows[:25]).all()
    assert fe.top[1] == 48.0


def test_lighting_ramp_breaks_fixed_thresholds_not_calibrated_ones() -> None:
    """A light that turns blue-ish (R and G dimmed) turns the white backdrop 'blue'."""
    from sloshlab.vision.segment import (
        THESIS_THRESHOLDS,
        LiquidSegmenter,
        calibrate_thresholds,
    )

    liquid, background, reference = _masks()
    thr = calibrate_thresholds(
        [_crop(seed=s) for s in range(5)], liquid, background, reference
    )
    ours = LiquidSegmenter(thr, (0, 0), reference)
    fixed = LiquidSegmenter(THESIS_THRESHOLDS, (0, 0))
    at_rest = fixed(_crop(seed=3))
    assert np.all(
        np.abs(at_rest.edge_rows[32:69] - EDGE) < 1.5
    )  # fine without the ramp
    dim_blue = _crop(gain=(0.95, 0.8, 0.6), seed=4)
    f = fixed(dim_blue)
    assert (
        f.top[1] == 0.0
    )  # the whole backdrop is "liquid": the peak is the crop's top row
    o = ours(dim_blue)
    assert np.all(np.abs(o.edge_rows[32:69] - EDGE) < 1.0)
    assert np.isnan(o.edge_rows[:25]).all()


def test_no_dye_is_refused() -> None:
    from sloshlab.errors import CalibrationError
    from sloshlab.vision.segment import calibrate_thresholds

    liquid, background, reference = _masks()
    grey = [np.full((H, W, 3), 200, np.uint8)] * 2
    with pytest.raises(CalibrationError, match="not distinguishable"):
        calibrate_thresholds(grey, liquid, background, reference, source="cam L")


def test_thresholds_validation() -> None:
    from sloshlab.errors import ConfigError
    from sloshlab.vision.segment import HsvThresholds, LiquidSegmenter

    with pytest.raises(ConfigError, match="hue_center"):
        HsvThresholds(200.0, 10.0, 50.0)
    with pytest.raises(ConfigError, match="reference region"):
        LiquidSegmenter(HsvThresholds(110.0, 10.0, 50.0, normalize=True), (0, 0), None)


def _moving_crop(edge: float, tilt: float, seed: int) -> np.ndarray:
    """Like :func:`_crop` with the edge at ``edge + tilt * (column - 50)`` [rows]."""
    rng = np.random.default_rng(seed)
    img = np.full((H, W, 3), 225.0)
    liquid = np.array([190.0, 60.0, 15.0])
    rows = np.arange(H)[:, None]
    e = edge + tilt * (np.arange(W)[None, :] - 50.0)
    cover = np.clip(rows + 0.5 - e, 0.0, 1.0)[..., None]
    cover[:, :30] = 0.0
    cover[:, 71:] = 0.0
    img = img * (1 - cover) + liquid * cover + rng.normal(0, 1.0, img.shape)
    out: np.ndarray = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    return out


def _seeded(edge: str = "threshold") -> tuple[object, np.ndarray]:
    from sloshlab.vision.segment import LiquidSegmenter, calibrate_thresholds

    liquid, background, reference = _masks()
    thr = calibrate_thresholds(
        [_crop(seed=s) for s in range(5)],
        liquid,
        background,
        reference,
        edge=edge,  # type: ignore[arg-type]
    )
    seeds = np.zeros(W, bool)
    seeds[34:67] = True
    return LiquidSegmenter(thr, (3, 5), reference, seeds), seeds


def _seeded_rule(
    seg: object, roi: np.ndarray, seeds: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The seeded rule written out on the whole crop: edges (full-frame rows) and tops.

    Returns the sub-pixel edge per column (NaN: none) and the top crop row of the run
    per column (-1: none).

    In-range mask of the normalised HSV, 5x1 closing, per seed column the run of
    liquid connected to the bottom row, and the row where the saturation crosses
    ``s_min`` between its top row and the one above (float32, as the segmenter).
    """
    import cv2

    mask, hsv = seg.mask(roi)  # type: ignore[attr-defined]
    closed = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 1), np.uint8)) > 0
    out = np.full(W, np.nan)
    tops = np.full(W, -1)
    thr = np.float32(seg.thresholds.s_min)  # type: ignore[attr-defined]
    for j in np.flatnonzero(seeds):
        if not closed[-1, j]:
            continue
        r = H - 1
        while r > 0 and closed[r - 1, j]:
            r -= 1
        if r == 0:
            sub = 0.0
        else:
            s1, s0 = np.float32(hsv[r, j, 1]), np.float32(hsv[r - 1, j, 1])
            frac = (thr - s0) / (s1 - s0) if s1 > s0 else np.float32(0.5)
            sub = (r - 1) + float(np.clip(frac, np.float32(0), np.float32(1)))
        out[j] = 5 + sub
        tops[j] = r
    return out, tops


@settings(max_examples=15, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-20.0, 125.0), st.floats(-0.4, 0.4)),
        min_size=2,
        max_size=6,
    )
)
def test_band_gives_the_whole_span_result(frames: list[tuple[float, float]]) -> None:
    """Segmenting a band below the previous edge never changes a frame's result.

    The frames' edges jump anywhere (above the crop, below it, by more than the band),
    so the band is used, and left for the whole span, in every order.
    """
    from sloshlab.vision.segment import LiquidSegmenter

    seg, seeds = _seeded()
    assert isinstance(seg, LiquidSegmenter)
    for k, (edge, tilt) in enumerate(frames):
        roi = _moving_crop(edge, tilt, seed=k)
        fe = seg(roi)
        fresh, _ = _seeded()
        again = fresh(roi)  # type: ignore[operator]
        np.testing.assert_array_equal(fe.edge_rows, again.edge_rows)
        assert fe.top == again.top and fe.area == again.area
        want, tops = _seeded_rule(seg, roi, seeds)
        np.testing.assert_array_equal(fe.edge_rows, want.astype(np.float32))
        if (tops >= 0).any():
            r = tops[tops >= 0]
            assert fe.top == (
                3 + float(np.flatnonzero(tops == r.min()).mean()),
                5 + r.min(),
            )
            assert fe.area == int(np.sum(H - r))
        else:
            assert fe.area == 0 and np.isnan(fe.top).all()


def test_band_gives_the_whole_span_profile_edge() -> None:
    """The profile edge (rows around the first liquid row) is also unchanged."""
    seg, _ = _seeded("profile")
    for k, edge in enumerate([60.0, 58.5, 30.0, 95.0, 2.0, 1.0, 40.0, 41.2]):
        roi = _moving_crop(edge, 0.2 * (-1) ** k, seed=k)
        fe = seg(roi)  # type: ignore[operator]
        fresh, _ = _seeded("profile")
        again = fresh(roi)  # type: ignore[operator]
        np.testing.assert_array_equal(fe.edge_rows, again.edge_rows)
        assert fe.top == again.top and fe.area == again.area
        assert abs(np.nanmedian(fe.edge_rows) - 5 - edge) < 2.0


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 700),
    st.integers(0, 2**32 - 1),
    st.sampled_from([(0, 255), (0, 3), (250, 255), (100, 101)]),
)
def test_median_gains_are_numpys_median(
    n: int, seed: int, span: tuple[int, int]
) -> None:
    from sloshlab.vision._segment_kernel import median_color, median_gains

    rng = np.random.default_rng(seed)
    px = rng.integers(*span, (n, 3), endpoint=True, dtype=np.uint8)
    med = np.median(px, axis=0)
    np.testing.assert_array_equal(median_color(px), med)
    want = np.diag(200.0 / np.maximum(med, 1.0))
    np.testing.assert_array_equal(median_gains(px, 200.0), want)
    strided = np.repeat(px, 2, axis=0)[::2]  # a view, as a boolean-mask gather is not
    np.testing.assert_array_equal(median_color(strided), med)


@pytest.mark.parametrize("half", [True, False])
def test_roi_converter_blocks_and_pixels_are_slices_of_the_region(half: bool) -> None:
    """``block`` and ``pixels`` convert only part of a region, to the same bytes."""
    av = pytest.importorskip("av")
    from sloshlab.vision.video import RoiConverter

    rng = np.random.default_rng(5)
    rgb = rng.integers(0, 256, (120, 160, 3)).astype(np.uint8)
    rgb[40:90] = [20, 60, 190]  # a saturated band, as a dye
    fr = av.VideoFrame.from_ndarray(rgb, format="rgb24").reformat(format="yuv420p")
    conv = RoiConverter((18, 10, 141, 107), half=half)
    full = conv(fr)
    assert full.shape[:2] == conv.shape
    crop = conv.crop(fr)
    assert (crop.height, crop.width) == conv.shape
    h, w = conv.shape
    for r0, c0, c1 in [
        (0, 0, w),
        (h - 1, 0, w),
        (7, 3, w - 5),
        (h // 2, w // 3, w // 3 + 1),
    ]:
        np.testing.assert_array_equal(crop.block(r0, c0, c1), full[r0:, c0:c1])
    for index in (
        np.arange(h * w),
        rng.choice(h * w, 50, replace=False),
        np.array([0]),
    ):
        np.testing.assert_array_equal(crop.pixels(index), full.reshape(-1, 3)[index])
