"""The height's level comes from the rest plane, each camera's edge offset is a nuisance.

A plane (or an m = 1 mode) through a cylinder keeps the liquid's volume only at the rest
level, so ``eta = R |g - g0|`` (issue 15, session 3). The threshold edge sits a
tilt-dependent distance below the contact line, nearly the same along the wall one
camera sees, and different for the two cameras: ``fit_planes(levels="camera")`` gives
each camera its own level and shares the slopes. References here are built from the
known plane and wall (rays to points on the cylinder), not from the fit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

R = 0.049
H0 = 0.078
# cameras above the extended plane at their own x, y for every slope below (far wall)
CAMS = (np.array([-0.18, 0.18, 0.16]), np.array([0.18, 0.18, 0.16]))


def _edge_rays(
    cam: np.ndarray, plane: tuple[float, float, float], drop: float, n: int = 120
) -> np.ndarray:
    """Rays from ``cam`` to the far half of the contact line, ``drop`` [m] below it."""
    c, a, b = plane
    phi = np.arctan2(-cam[1], -cam[0]) + np.linspace(-1.0, 1.0, n)
    x, y = R * np.cos(phi), R * np.sin(phi)
    pts = np.stack([x, y, c + a * x + b * y - drop], -1)
    return np.asarray(pts - cam, dtype=np.float64)


def _cams(
    plane: tuple[float, float, float], drops: tuple[float, float]
) -> list[tuple[np.ndarray, np.ndarray]]:
    return [
        (o, _edge_rays(o, plane, dz)[None]) for o, dz in zip(CAMS, drops, strict=True)
    ]


@settings(max_examples=30, deadline=None)
@given(
    a=st.floats(-0.2, 0.2),
    b=st.floats(-0.2, 0.2),
    drop_l=st.floats(0.0, 3e-3),
    drop_r=st.floats(0.0, 3e-3),
)
def test_camera_levels_give_the_slopes_for_any_edge_offsets(
    a: float, b: float, drop_l: float, drop_r: float
) -> None:
    from sloshlab.vision.surface import fit_planes, peak_from_planes

    plane = (H0, a, b)
    fit = fit_planes(
        _cams(plane, (drop_l, drop_r)), R, init=(H0, 0, 0), levels="camera"
    )
    np.testing.assert_allclose(fit.coef[0, 1:], (a, b), rtol=0, atol=1e-8)
    assert fit.levels is not None
    np.testing.assert_allclose(
        fit.levels[0], (H0 - drop_l, H0 - drop_r), rtol=0, atol=1e-9
    )
    eta, peak = peak_from_planes(fit.coef, (H0, 0.0, 0.0), R, level="rest")
    assert eta[0] == pytest.approx(R * np.hypot(a, b), abs=1e-10)
    assert peak[0, 2] == pytest.approx(H0 + R * np.hypot(a, b), abs=1e-10)


def test_a_shared_level_turns_different_offsets_into_a_slope_error() -> None:
    """What the camera levels remove: 0.5 and 2.35 px-like offsets (0.3, 1.5 mm)."""
    from sloshlab.vision.surface import fit_planes, peak_from_planes

    plane = (H0, 0.2, -0.1)
    data = _cams(plane, (0.3e-3, 1.5e-3))
    shared = fit_planes(data, R, init=(H0, 0, 0))
    per_cam = fit_planes(data, R, init=(H0, 0, 0), levels="camera")
    true = R * np.hypot(0.2, -0.1)
    e_shared = peak_from_planes(shared.coef, (H0, 0, 0), R, level="rest")[0][0]
    e_cam = peak_from_planes(per_cam.coef, (H0, 0, 0), R, level="rest")[0][0]
    e_fit = peak_from_planes(shared.coef, (H0, 0, 0), R, level="fit")[0][0]
    assert abs(e_cam - true) < 1e-9 * R
    assert abs(e_shared - true) > 0.1e-3
    assert abs(e_fit - true) > 0.2e-3  # the level error enters


def test_an_absent_camera_takes_the_other_level() -> None:
    from sloshlab.vision.surface import fit_planes

    plane = (H0, 0.1, 0.05)
    data = _cams(plane, (1e-3, 2e-3))
    two = [(o, np.concatenate([d, d], axis=0)) for o, d in data]
    two[1][1][1] = np.nan  # frame 1: the right camera sees nothing
    fit = fit_planes(two, R, init=(H0, 0, 0), levels="camera")
    assert fit.levels is not None
    np.testing.assert_allclose(fit.coef[:, 1:], [plane[1:]] * 2, atol=1e-8)
    np.testing.assert_allclose(fit.levels[1], H0 - 1e-3, atol=1e-7)
    assert fit.cov is not None and np.isfinite(fit.cov[1]).all()


def test_rest_level_uncertainty_matches_a_monte_carlo(rng: np.random.Generator) -> None:
    from sloshlab.vision.quality import plane_eta_uncertainty

    coef = np.array([[H0 + 1e-3, 0.12, -0.05]])
    L = np.array([[2e-4, 0, 0], [3e-3, 2e-3, 0], [-1e-3, 1e-3, 4e-3]])
    cov = (L @ L.T)[None]
    s = rng.multivariate_normal(coef[0], cov[0], 200_000)
    mc = float(np.std(R * np.hypot(s[:, 1], s[:, 2])))
    u = plane_eta_uncertainty(coef, cov, (H0, 0, 0), R, level="rest")[0]
    assert u == pytest.approx(mc, rel=0.02)
    u_fit = plane_eta_uncertainty(coef, cov, (H0, 0, 0), R, level="fit")[0]
    mc_fit = float(np.std(s[:, 0] + R * np.hypot(s[:, 1], s[:, 2])))
    assert u_fit == pytest.approx(mc_fit, rel=0.02)
    assert abs(u_fit - u) > 0.05 * u  # the level's variance is what differs


def test_bad_level_names_are_refused() -> None:
    from sloshlab.errors import ConfigError
    from sloshlab.vision.surface import fit_planes, peak_from_planes

    with pytest.raises(ConfigError, match="level must be"):
        peak_from_planes(np.zeros((1, 3)), (H0, 0, 0), R, level="axis")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="levels must be"):
        fit_planes(_cams((H0, 0, 0), (0, 0)), R, init=(H0, 0, 0), levels="x")  # type: ignore[arg-type]
