"""``fit_planes(shape="bessel2")``: the first two antisymmetric modes and their silhouette.

Where the second radial mode (``xi_12 = 5.3314``) opposes the first at the wall, the
surface inside the container rises above the contact line, and a camera's upper edge is
that interior silhouette. Reference edge rays are built here from the geometry: per wall
azimuth, bisection on the wall point's height with a dense silhouette search (2000
points) and a dense quadrature of the exponential path (2000 points), with scipy's J1,
independently of the fit's 49-point chord samples and Gauss-Laguerre nodes.
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.vision

R = 0.045
H0 = 0.072
XI1 = 1.8411837813406593  # first zero of J1'
XI2 = 5.331442773525033  # second zero of J1' (Abramowitz & Stegun table 9.5)


def _surface(par: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``c + A1 J1(xi1 r/R)/J1(xi1) cos(.) + A2 J1(xi2 r/R)/J1(xi2) cos(.)``.

    ``par = (c, a1, b1, a2, b2)``: each mode's contact line is ``a_k x + b_k y``.
    """
    from scipy.special import j1

    c, a1, b1, a2, b2 = par
    r, th = np.hypot(x, y), np.arctan2(y, x)
    out = np.full(np.shape(x), c, dtype=np.float64)
    for (a, b), xi in (((a1, b1), XI1), ((a2, b2), XI2)):
        amp, th0 = R * np.hypot(a, b), np.arctan2(b, a)
        out = out + amp * j1(xi * r / R) / j1(xi) * np.cos(th - th0)
    return out


def _gap(o: np.ndarray, p: np.ndarray, par: np.ndarray, tau: float) -> float:
    """``E[P_z(l) - z_s(P(l))]`` of the ray through the far-wall point ``p``.

    The chord runs from ``p`` back towards the camera ``o``; the path starts at the
    chord's point deepest below the surface (a silhouette when it lies inside), ``l``
    is exponential with mean ``tau`` from there and cut at the chord's end (its mass
    beyond is put there).
    """
    u = (o - p) / np.linalg.norm(o - p)
    chord = -2.0 * (p[0] * u[0] + p[1] * u[1]) / (u[0] ** 2 + u[1] ** 2)
    s = np.linspace(0.0, chord, 2000)
    pts = p + s[:, None] * u
    below = _surface(par, pts[:, 0], pts[:, 1]) - pts[:, 2]
    s0 = float(s[int(np.argmax(below))]) if below.max() > below[0] + 1e-7 else 0.0
    ell = np.linspace(0.0, chord - s0, 2000)
    q = p + (s0 + ell)[:, None] * u
    g = q[:, 2] - _surface(par, q[:, 0], q[:, 1])
    dens = np.exp(-ell / tau) / tau
    return float(np.trapezoid(g * dens, ell)) + float(np.exp(-ell[-1] / tau) * g[-1])


def _edge_rays(o: np.ndarray, par: np.ndarray, tau: float) -> np.ndarray:
    """Far-wall edge rays of camera ``o`` on the surface ``par``, shape (1, p, 3)."""
    dirs = []
    for ang in np.linspace(0, 2 * np.pi, 120, endpoint=False):
        w = R * np.array([np.cos(ang), np.sin(ang)])
        if (w[0] * (w[0] - o[0]) + w[1] * (w[1] - o[1])) <= 0:
            continue
        zlo, zhi = H0 - 0.04, H0 + 0.04
        if not (
            _gap(o, np.array([*w, zlo]), par, tau)
            < 0
            < _gap(o, np.array([*w, zhi]), par, tau)
        ):
            continue
        for _ in range(30):
            z = 0.5 * (zlo + zhi)
            zlo, zhi = (
                (z, zhi) if _gap(o, np.array([*w, z]), par, tau) < 0 else (zlo, z)
            )
        p = np.array([*w, 0.5 * (zlo + zhi)])
        # keep rays whose start is clear: where the wall point and an interior point
        # are nearly as deep the start jumps and the bisection ends on the jump
        if abs(_gap(o, p, par, tau)) < 1e-6 and _start_margin(o, p, par) > 5e-5:
            dirs.append(p - o)
    return np.array(dirs)[None]


def _start_margin(o: np.ndarray, p: np.ndarray, par: np.ndarray) -> float:
    """Depth of the chord's deepest point within 5 mm of the wall minus beyond [m]."""
    u = (o - p) / np.linalg.norm(o - p)
    chord = -2.0 * (p[0] * u[0] + p[1] * u[1]) / (u[0] ** 2 + u[1] ** 2)
    s = np.linspace(0.0, chord, 2000)
    pts = p + s[:, None] * u
    below = _surface(par, pts[:, 0], pts[:, 1]) - pts[:, 2]
    wall = s < 5e-3
    if wall.all():
        return float("inf")
    return float(abs(below[wall].max() - below[~wall].max()))


CAMS = (np.array([-0.16, -0.22, 0.115]), np.array([0.16, -0.22, 0.115]))


@pytest.fixture(scope="module")
def opposed() -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """Mode 1 (12 mm at the wall) and mode 2 (-3 mm) facing the cameras' far wall."""
    par = np.array([H0, 0.0, 12e-3 / R, 0.0, -3e-3 / R])
    return par, [(o, _edge_rays(o, par, 6e-3)) for o in CAMS]


def test_the_reference_surface_rises_above_its_contact_line_inside() -> None:
    """The case the shape is for: the interior is higher than the crest on the wall."""
    par = np.array([H0, 0.0, 12e-3 / R, 0.0, -3e-3 / R])
    y = np.linspace(0.0, R, 200)
    z = _surface(par, np.zeros_like(y), y)
    assert z.max() > z[-1] + 1e-3  # more than 1 mm above the wall's 9 mm crest


def test_two_modes_recover_the_wall_and_one_mode_does_not(
    opposed: tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]],
) -> None:
    from sloshlab.vision.surface import fit_planes, peak_from_planes

    par, cams = opposed
    assert all(d.shape[1] > 20 for _, d in cams)
    rest = np.array([H0, 0.0, 0.0])
    wall = np.array([H0, par[1] + par[3], par[2] + par[4]])
    true_eta = R * np.hypot(wall[1], wall[2])
    two = fit_planes(cams, R, init=rest, depth=[6e-3, 6e-3], shape="bessel2")
    one = fit_planes(
        cams, R, init=rest, depth=[6e-3, 6e-3], shape="bessel", edge_rule="ray_mean"
    )
    assert two.mode2 is not None
    # 49 chord samples (about 2 mm apart, the silhouette refined by a parabola) and 8
    # Gauss-Laguerre nodes against the dense reference: measured 1.3 um at the wall
    at_wall = np.array([1.0, R, R])
    np.testing.assert_allclose(two.coef[0] * at_wall, wall * at_wall, atol=1e-5)
    np.testing.assert_allclose(two.mode2[0] * R, par[3:] * R, atol=1e-5)
    eta2 = peak_from_planes(two.coef, rest, R)[0][0]
    eta1 = peak_from_planes(one.coef, rest, R)[0][0]
    assert abs(eta2 - true_eta) < 0.005 * true_eta
    assert abs(eta1 - true_eta) > 4 * abs(eta2 - true_eta)
    assert two.rms[0] * 5 < one.rms[0]


def test_a_first_mode_surface_does_not_use_the_second() -> None:
    """Without a second mode the fit is the first mode's ``ray_mean`` fit."""
    from sloshlab.vision.surface import fit_planes

    par = np.array([H0, 0.16 * 0.06, -0.08 * 0.06, 0.0, 0.0])
    cams = [(o, _edge_rays(o, par, 4e-3)) for o in CAMS]
    rest = np.array([H0, 0.0, 0.0])
    two = fit_planes(cams, R, init=rest, depth=[4e-3, 4e-3], shape="bessel2")
    one = fit_planes(
        cams, R, init=rest, depth=[4e-3, 4e-3], shape="bessel", edge_rule="ray_mean"
    )
    assert two.mode2 is not None
    np.testing.assert_array_equal(two.mode2, 0.0)
    at_wall = np.array([1.0, R, R])
    np.testing.assert_allclose(two.coef[0] * at_wall, par[:3] * at_wall, atol=1e-5)
    np.testing.assert_allclose(two.coef * at_wall, one.coef * at_wall, atol=1e-5)


def test_one_camera_with_the_second_mode_held_finds_the_wall(
    opposed: tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]],
) -> None:
    from sloshlab.vision.surface import fit_planes

    par, cams = opposed
    wall = np.array([H0, par[1] + par[3], par[2] + par[4]])
    f = fit_planes(
        cams[:1],
        R,
        init=(H0, 0.0, 0.0),
        depth=[6e-3],
        shape="bessel2",
        mode2=par[None, 3:],
    )
    assert f.mode2 is not None
    np.testing.assert_array_equal(f.mode2[0], par[3:])
    at_wall = np.array([1.0, R, R])
    np.testing.assert_allclose(f.coef[0] * at_wall, wall * at_wall, atol=1e-5)


def test_bad_two_mode_arguments_are_refused() -> None:
    from sloshlab.errors import ConfigError, ShapeError
    from sloshlab.vision.surface import fit_planes

    o = CAMS[0]
    d = np.tile(np.array([0.16, 0.26, -0.045]), (2, 5, 1))
    with pytest.raises(ConfigError, match="needs an edge depth"):
        fit_planes([(o, d)], R, init=(H0, 0, 0), shape="bessel2")
    with pytest.raises(ShapeError, match=r"mode2 with shape \(2, 2\)"):
        fit_planes(
            [(o, d)], R, init=(H0, 0, 0), depth=[1e-3], shape="bessel2", mode2=[0, 0]
        )
    with pytest.raises(ConfigError, match="shape must be"):
        fit_planes([(o, d)], R, init=(H0, 0, 0), shape="cone")  # type: ignore[arg-type]
