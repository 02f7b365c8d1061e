"""Generator 1's Bessel surface (``SurfaceMotion(shape="bessel")``) against a dense path."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.vision

XI = 1.8411837813406593  # first zero of J1'


def _dense_path(
    p_in: np.ndarray, p_out: np.ndarray, h0: float, a: float, b: float, radius: float
) -> np.ndarray:
    """Path below ``h0 + (a x + b y) J1(xi r/R) / (J1(xi) r/R)`` along each chord."""
    from scipy.special import j1

    s = (np.arange(4000) + 0.5) / 4000
    p = p_in[:, None, :] + s[None, :, None] * (p_out - p_in)[:, None, :]
    rho = np.hypot(p[..., 0], p[..., 1]) / radius
    surf = h0 + (a * p[..., 0] + b * p[..., 1]) * j1(XI * rho) / (rho * j1(XI))
    below = (p[..., 2] < surf).mean(axis=1)
    return np.asarray(np.linalg.norm(p_out - p_in, axis=1) * below)


def test_bessel_render_matches_a_dense_path_and_differs_from_the_plane() -> None:
    """Pixel colours of the Bessel surface follow Beer-Lambert on the dense path."""
    from sloshlab.vision.synthetic import (
        _ALPHA_LIQUID,
        _build_scene,
        _render,
        default_rig,
    )

    rig = default_rig()
    scene = _build_scene(rig, rig.marker2cam_left, 2, 0.4)
    a, b = 0.2, -0.1
    img = _render(scene, rig, (a, b), "bessel")
    flat = _render(scene, rig, (a, b), "plane")
    rng = np.random.default_rng(5)
    pick = rng.choice(scene.pix.size, 300, replace=False)
    rows = (pick[:, None] * scene.ss2 + np.arange(scene.ss2)[None, :]).ravel()
    L = _dense_path(
        scene.p_in[rows], scene.p_out[rows], rig.fill_height, a, b, rig.radius
    ).reshape(-1, scene.ss2, 1)
    want = (scene.base[pick] * np.exp(-L * _ALPHA_LIQUID[None, None, :])).mean(axis=1)
    got = img.reshape(-1, 3)[scene.pix[pick]]
    np.testing.assert_allclose(got, want, atol=1.5)
    # the curved surface changes what the camera sees (the plane's image is off)
    assert np.abs(flat.reshape(-1, 3)[scene.pix[pick]] - want).max() > 10.0


def test_bessel_at_rest_is_the_plane() -> None:
    """Without tilt both shapes are the flat rest surface."""
    from sloshlab.vision.synthetic import _build_scene, _render, default_rig

    rig = default_rig()
    scene = _build_scene(rig, rig.marker2cam_right, 2, 0.4)
    np.testing.assert_allclose(
        _render(scene, rig, (0.0, 0.0), "bessel"),
        _render(scene, rig, (0.0, 0.0), "plane"),
        atol=1e-3,
    )
