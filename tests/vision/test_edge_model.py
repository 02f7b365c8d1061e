"""Forward edge model: the profile edge and the points at the edge's path in the liquid."""

from __future__ import annotations

from typing import Literal

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytestmark = pytest.mark.vision

R = 0.049
H0 = 0.078
H, W = 40, 30


def _srgb(linear: np.ndarray) -> np.ndarray:
    """sRGB encoding (IEC 61966-2-1) of linear values on the 0..255 scale."""
    v = np.clip(linear / 255.0, 0.0, 1.0)
    return 255.0 * np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def _step_crop(edge: float, seed: int, *, srgb: bool = False) -> np.ndarray:
    """Grey backdrop over a dyed liquid from row ``edge`` down (box-filtered), BGR uint8.

    The pixel straddling the edge mixes the two in linear light; ``srgb`` encodes it.
    """
    rng = np.random.default_rng(seed)
    rows = np.arange(H, dtype=float)[:, None, None]
    cover = np.clip(rows + 0.5 - edge, 0.0, 1.0)
    bg = np.array([200.0, 200.0, 200.0])
    liquid = np.array([150.0, 40.0, 8.0])
    img = np.broadcast_to(bg * (1 - cover) + liquid * cover, (H, W, 3))
    if srgb:
        img = _srgb(img)
    img = img + rng.normal(0.0, 0.5, img.shape)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


@settings(max_examples=25, deadline=None)
@given(st.floats(10.0, 30.0), st.booleans())
def test_profile_edge_has_no_subpixel_phase_bias(edge: float, srgb: bool) -> None:
    from sloshlab.vision.segment import HsvThresholds, LiquidSegmenter

    bg, lq = np.array([200.0, 200.0, 200.0]), np.array([150.0, 40.0, 8.0])
    if srgb:
        bg, lq = _srgb(bg), _srgb(lq)
    thr = HsvThresholds(
        112.0,
        30.0,
        60.0,
        0.0,
        False,
        (float(bg[0]), float(bg[1]), float(bg[2])),
        (float(lq[0]), float(lq[1]), float(lq[2])),
        "srgb" if srgb else "linear",
    )
    assert thr.edge_model == "profile"
    crop = _step_crop(edge, seed=int(edge * 1000), srgb=srgb)
    fe = LiquidSegmenter(thr, (0, 0))(crop)
    # the step between pixel centres is found to a few hundredths of a pixel, at any
    # sub-pixel phase (the saturation-threshold crossing is off by up to half a pixel):
    # the columns' mean has no bias; each column scatters with the sensor noise
    # (0.5 grey levels give ~0.02 px rms, single columns up to ~0.07 px)
    assert abs(float(np.mean(fe.edge_rows)) - edge) < 0.02
    np.testing.assert_allclose(fe.edge_rows, edge, atol=0.12)


def test_srgb_profile_read_as_linear_light_is_biased() -> None:
    """Mixing happens in linear light: an sRGB video read as linear misplaces the edge."""
    from sloshlab.vision.segment import HsvThresholds, LiquidSegmenter

    bg, lq = _srgb(np.array([200.0, 200.0, 200.0])), _srgb(np.array([150.0, 40.0, 8.0]))
    thr = HsvThresholds(
        112.0, 30.0, 60.0, 0.0, False, tuple(bg.tolist()), tuple(lq.tolist()), "linear"
    )
    err = [
        float(
            np.median(
                LiquidSegmenter(thr, (0, 0))(_step_crop(e, 0, srgb=True)).edge_rows
            )
        )
        - e
        for e in np.linspace(20.0, 21.0, 11)
    ]
    assert np.abs(err).max() > 0.1


def test_threshold_edge_is_off_by_a_fraction_of_a_pixel() -> None:
    from sloshlab.vision.segment import HsvThresholds, LiquidSegmenter

    thr = HsvThresholds(112.0, 30.0, 60.0, 0.0, False)
    assert thr.edge_model == "threshold"
    seg = LiquidSegmenter(thr, (0, 0))
    err = [
        float(np.median(seg(_step_crop(e, 0)).edge_rows)) - e
        for e in np.linspace(20.0, 21.0, 11)
    ]
    # the 60-saturation crossing of a box-filtered step: 0.2-0.4 px above it
    assert np.abs(err).max() > 0.15


def _liquid_path(
    o: np.ndarray, d: np.ndarray, coef: tuple[float, float, float]
) -> float:
    """Path of the ray ``o + s d`` inside the cylinder and below the plane (sampled)."""
    s = np.linspace(0.0, 1.0, 50001)
    p = o + s[:, None] * d
    inside = np.hypot(p[:, 0], p[:, 1]) < R
    below = p[:, 2] < coef[0] + coef[1] * p[:, 0] + coef[2] * p[:, 1]
    return float(np.count_nonzero(inside & below) * (s[1] - s[0]) * np.linalg.norm(d))


@settings(max_examples=12, deadline=None)
@given(
    st.floats(-0.25, 0.25),
    st.floats(-0.25, 0.25),
    st.floats(-0.02, 0.08),
    st.floats(-1.0, 1.0),
    st.floats(0.5e-3, 4e-3),
)
def test_edge_points_lie_on_the_plane_for_rays_with_the_edge_path(
    a: float, b: float, cam_up: float, column: float, tau: float
) -> None:
    """The ray whose path below the plane is ``tau`` gives a point on the plane."""
    from sloshlab.vision.edge_model import edge_points
    from sloshlab.vision.surface import wall_intersections

    coef = (H0, a, b)
    o = np.array([0.0, -0.3, H0 + cam_up])
    # a ray towards a wall column; find its elevation where the liquid path is tau
    target_x = 0.8 * R * column

    def ray(elev: float) -> np.ndarray:
        d = np.array([target_x, 0.3, elev])
        return np.asarray(d / np.linalg.norm(d) * 0.5)  # crosses the container

    lo, hi = -0.5, 0.5  # the liquid path grows as the ray goes down
    if not (_liquid_path(o, ray(lo), coef) > tau > _liquid_path(o, ray(hi), coef)):
        return
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if _liquid_path(o, ray(mid), coef) > tau:
            lo = mid
        else:
            hi = mid
    d = ray(0.5 * (lo + hi))
    near, far, _ = wall_intersections(o, d[None, None, :], R)
    p = edge_points(near, far, np.array([coef]), tau)[0, 0]
    plane = coef[0] + coef[1] * p[0] + coef[2] * p[1]
    # the sampled path is good to 10 um; the plane's slope is at most 0.25
    assert abs(p[2] - plane) < 5e-5
    assert np.hypot(p[0], p[1]) <= R + 1e-9


XI = 1.8412  # first zero of J1' (the thesis' first antisymmetric mode)


def _surface(shape: str, coef: np.ndarray, x: float, y: float) -> float:
    """Plane, or the first antisymmetric Bessel mode with the same wall contact line."""
    from scipy.special import j1

    c, a, b = coef
    if shape == "plane":
        return float(c + a * x + b * y)
    r = np.hypot(x, y)
    amp, th0 = R * np.hypot(a, b), np.arctan2(b, a)
    return float(c + amp * j1(XI * r / R) / j1(XI) * np.cos(np.arctan2(y, x) - th0))


@pytest.mark.parametrize("shape", ["plane", "bessel"])
def test_fit_with_the_edge_depth_recovers_the_surface(
    shape: Literal["plane", "bessel"],
) -> None:
    """Edge rays built for ``tau`` give the surface back; the back-projection does not."""
    from sloshlab.vision.surface import fit_planes, peak_from_planes

    tau = 2e-3
    coef = np.array([H0, 0.2, -0.1])
    rng = np.random.default_rng(4)
    cams = []
    for o in (np.array([-0.2, -0.2, H0 + 0.045]), np.array([0.2, -0.2, H0 + 0.045])):
        # far-wall edge rays: the point tau back along the ray from the wall point is on
        # the surface (built from the geometry by bisection, not from the code)
        ang = np.linspace(0, 2 * np.pi, 400, endpoint=False)
        dirs = []
        for w in np.stack([R * np.cos(ang), R * np.sin(ang)], axis=1):
            zlo, zhi = H0 - 0.03, H0 + 0.03
            for _ in range(50):
                z = 0.5 * (zlo + zhi)
                p = np.array([w[0], w[1], z])
                q = p - tau * (p - o) / np.linalg.norm(p - o)
                g = q[2] - _surface(shape, coef, q[0], q[1])
                zlo, zhi = (z, zhi) if g < 0 else (zlo, z)
            d = p - o
            # keep far-wall edges: the ray crosses the cylinder before p, and where it
            # enters the cylinder it is above the surface (its liquid path ends at p)
            t = np.linspace(0.0, 0.999, 400)
            pts = o + t[:, None] * d
            ins = np.hypot(pts[:, 0], pts[:, 1]) < R
            if ins.any():
                e = pts[np.argmax(ins)]
                if e[2] > _surface(shape, coef, e[0], e[1]):
                    dirs.append(d + rng.normal(0.0, 1e-7, 3))
        cams.append((o, np.array(dirs)[None]))
    rest = (H0, 0.0, 0.0)
    fit = fit_planes(cams, R, init=rest, depth=[tau, tau], max_offset=0.95, shape=shape)
    np.testing.assert_allclose(fit.coef[0], coef, atol=3e-5)
    eta = peak_from_planes(fit.coef, np.array(rest), R)[0][0]
    true_eta = R * np.hypot(coef[1], coef[2])
    assert abs(eta - true_eta) < 0.005 * true_eta
    old = fit_planes(cams, R, init=rest, max_offset=0.95)
    eta_old = peak_from_planes(old.coef, np.array(rest), R)[0][0]
    assert abs(eta_old - true_eta) > 0.01 * true_eta  # the back-projection is biased
