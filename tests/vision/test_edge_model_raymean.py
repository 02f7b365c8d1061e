"""The ``ray_mean`` edge rule: the surface's mean height along an edge ray's path.

Reference rays are built from the geometry by bisection with a dense quadrature of the
exponential path distribution, independently of :func:`~sloshlab.vision.surface.ray_mean_terms`
(which uses Gauss-Laguerre nodes and a silhouette search).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytestmark = pytest.mark.vision

R = 0.045
H0 = 0.072
XI = 1.8411837813406593  # first zero of J1'


def _bessel(coef: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """First antisymmetric mode with wall contact line ``c + a x + b y``."""
    from scipy.special import j1

    c, a, b = coef
    r = np.hypot(x, y)
    amp, th0 = R * np.hypot(a, b), np.arctan2(b, a)
    out = c + amp * j1(XI * r / R) / j1(XI) * np.cos(np.arctan2(y, x) - th0)
    return np.asarray(out, dtype=np.float64)


def _mean_gap(o: np.ndarray, p: np.ndarray, coef: np.ndarray, tau: float) -> float:
    """``E[P_z(l) - z_s(P(l))]`` back from the wall point ``p`` towards the camera ``o``.

    ``l`` is exponential with mean ``tau``, cut at the chord's other end (its mass
    beyond is put there); dense trapezoid on 2000 points.
    """
    u = (o - p) / np.linalg.norm(o - p)
    # the chord's other end: where the ray, going back, leaves the cylinder
    bq = 2.0 * (p[0] * u[0] + p[1] * u[1])
    aq = u[0] ** 2 + u[1] ** 2
    chord = -bq / aq  # p is on the wall: c = 0 in the quadratic
    ell = np.linspace(0.0, chord, 2000)
    pts = p + ell[:, None] * u
    g = pts[:, 2] - _bessel(coef, pts[:, 0], pts[:, 1])
    dens = np.exp(-ell / tau) / tau
    inside = float(np.trapezoid(g * dens, ell))
    return inside + float(np.exp(-chord / tau)) * float(g[-1])


def _deepest_at_wall(o: np.ndarray, p: np.ndarray, coef: np.ndarray) -> bool:
    """True when the wall point is the chord's point furthest below the surface."""
    u = (o - p) / np.linalg.norm(o - p)
    chord = -2.0 * (p[0] * u[0] + p[1] * u[1]) / (u[0] ** 2 + u[1] ** 2)
    s = np.linspace(0.0, chord, 400)
    pts = p + s[:, None] * u
    h = _bessel(coef, pts[:, 0], pts[:, 1]) - pts[:, 2]
    return bool(h[1:].max() <= h[0] + 1e-7)


def _edge_rays(
    o: np.ndarray, coef: np.ndarray, tau: float, rng: np.random.Generator
) -> np.ndarray:
    """Far-wall edge rays of camera ``o`` whose mean path condition holds, (1, p, 3)."""
    dirs = []
    for ang in np.linspace(0, 2 * np.pi, 160, endpoint=False):
        w = R * np.array([np.cos(ang), np.sin(ang)])
        # far wall only: the wall point's outward normal points away from the camera
        if (w[0] * (w[0] - o[0]) + w[1] * (w[1] - o[1])) <= 0:
            continue
        zlo, zhi = H0 - 0.04, H0 + 0.04
        if not (_mean_gap(o, np.array([*w, zlo]), coef, tau) < 0):
            continue
        if not (_mean_gap(o, np.array([*w, zhi]), coef, tau) > 0):
            continue
        for _ in range(32):
            z = 0.5 * (zlo + zhi)
            g = _mean_gap(o, np.array([*w, z]), coef, tau)
            zlo, zhi = (z, zhi) if g < 0 else (zlo, z)
        p = np.array([*w, 0.5 * (zlo + zhi)])
        if _deepest_at_wall(o, p, coef):
            dirs.append(p - o + rng.normal(0.0, 1e-8, 3))
    return np.array(dirs)[None]


def test_ray_mean_recovers_a_bessel_surface_and_the_point_rule_does_not() -> None:
    """Edge rays built for the mean-path condition give the Bessel surface back."""
    from sloshlab.vision.surface import fit_planes, peak_from_planes

    tau = 6e-3
    coef = np.array([H0, 0.16, -0.08])
    rng = np.random.default_rng(3)
    cams = [
        (o, _edge_rays(o, coef, tau, rng))
        for o in (np.array([-0.16, -0.22, 0.16]), np.array([0.16, -0.22, 0.16]))
    ]
    assert all(d.shape[1] > 30 for _, d in cams)
    rest = np.array([H0, 0.0, 0.0])
    true_eta = R * np.hypot(coef[1], coef[2])
    fits = {
        rule: fit_planes(
            cams, R, init=rest, depth=[tau, tau], shape="bessel", edge_rule=rule
        )
        for rule in ("ray_mean", "point")
    }
    np.testing.assert_allclose(fits["ray_mean"].coef[0], coef, atol=3e-6)
    err = {
        k: abs(peak_from_planes(f.coef, rest, R)[0][0] - true_eta)
        for k, f in fits.items()
    }
    assert err["ray_mean"] < 5e-4 * true_eta
    # the point at tau on the flat-topped surface is off: Jensen across the wall
    assert err["point"] > 5 * err["ray_mean"]
    assert err["point"] > 0.005 * true_eta


@settings(max_examples=10, deadline=None)
@given(st.floats(-0.01, 0.01), st.floats(1e-3, 9e-3), st.floats(0.03, 0.12))
def test_ray_mean_on_a_flat_surface_is_the_point_at_the_depth(
    dc: float, tau: float, cam_up: float
) -> None:
    """A flat surface: the ray's mean height is the height at the mean path."""
    from sloshlab.vision.surface import edge_points, ray_mean_terms, wall_intersections

    c = H0 + dc
    o = np.array([0.02, -0.25, c + cam_up])
    ang = np.linspace(0.3, np.pi - 0.3, 30)
    w = np.stack([R * np.cos(ang), R * np.sin(ang), np.full(ang.size, c - 2e-3)], 1)
    d = (w - o)[None]
    near, far, _ = wall_intersections(o, d, R)
    cf = np.array([[c, 0.0, 0.0]])
    x, y, z = ray_mean_terms(near, far, cf, tau, R)
    p = edge_points(near, far, cf, tau)
    # the path is cut at the chord (> 50 mm here): E[min(l, L)] = tau (1 - e^(-L/tau))
    np.testing.assert_allclose(z, p[..., 2], atol=0.01 * tau)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(y))


def test_the_plane_shape_ignores_the_edge_rule_and_a_bad_rule_is_refused() -> None:
    """``shape="plane"``: the rule changes nothing; an unknown rule is a ConfigError."""
    from sloshlab.errors import ConfigError
    from sloshlab.vision.surface import fit_planes

    coef = np.array([H0, 0.2, 0.1])
    rng = np.random.default_rng(0)
    o = np.array([-0.16, -0.22, 0.115])
    cams = [(o, _edge_rays(o, coef, 3e-3, rng))]
    kw = {"init": (H0, 0.0, 0.0), "depth": [3e-3], "shape": "plane"}
    a = fit_planes(cams, R, edge_rule="point", **kw)  # type: ignore[arg-type]
    b = fit_planes(cams, R, edge_rule="ray_mean", **kw)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.coef, b.coef)
    with pytest.raises(ConfigError, match="edge_rule"):
        fit_planes(cams, R, edge_rule="mean", **kw)  # type: ignore[arg-type]
