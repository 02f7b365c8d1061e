"""Regression tests (review of issue 13): the general-orientation models against a
spherical pendulum integrated here in WORLD axes (no sloshlab frame/model code used for
the reference).

Reference: the rod direction u (pivot -> bob, world) of a pendulum of length
l = g/omega^2 hinged at d = pivot_height along the container axis a above the bottom O:
``u'' = F - (u.F) u - |u'|^2 u``, ``F = (-g z - p'')/l - 2 zeta omega (u' - W x u)``,
``p = O + d a``, ``W = a x a'`` (damping relative to the non-spinning container).
Wall height (PEN-tan) as a world vector: ``R u_perp / (-u.a)``.

* P6D equals it (eta and the crest vector): a tilt about a turning axis, own spin.
* multimode with one mode equals its linearisation (l u_perp), small amplitude.
* ``SloshResult.direction`` is documented as the world azimuth of the highest wall
  point: after a turning tilt back to upright it must be the reference's world azimuth
  (it was off by the swept solid angle, 5.8 deg here, before the review of issue 13).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from sloshlab.sloshing import Container, motion_from_ee, predict

DT = 0.002
C = Container(radius=0.035, fill_height=0.049, n_modes=3)
M = C.mode(1)
ZW = np.array([0.0, 0.0, 1.0])


def _law(t: NDArray[np.float64], t0: float, te: float) -> NDArray[np.float64]:
    tau = np.clip((t - t0) / te, 0.0, 1.0)
    return tau**5 * (126 - 420 * tau + 540 * tau**2 - 315 * tau**3 + 70 * tau**4)


def _axis(t: NDArray[np.float64], tilt: float) -> NDArray[np.float64]:
    psi = tilt * (_law(t, 0.3, 0.8) - _law(t, 1.6, 0.8))
    phi = np.pi * _law(t, 0.4, 1.6)
    return np.stack(
        [np.sin(psi) * np.cos(phi), np.sin(psi) * np.sin(phi), np.cos(psi)], axis=1
    )


def _origin(t: NDArray[np.float64], scale: float = 1.0) -> NDArray[np.float64]:
    o = np.zeros((t.shape[0], 3))
    o[:, 0] = 0.2 * scale * _law(t, 0.5, 1.0)
    return o


def _poses(
    t: NDArray[np.float64], tilt: float, scale: float = 1.0
) -> NDArray[np.float64]:
    a = _axis(t, tilt)
    rot = np.cross(ZW, a)
    nrm = np.linalg.norm(rot, axis=1, keepdims=True)
    ang = np.arctan2(nrm[:, 0], a[:, 2])
    rv = np.where(nrm > 0, rot / np.where(nrm > 0, nrm, 1.0), 0.0) * ang[:, None]
    R = Rotation.from_rotvec(rv).as_matrix()
    R = R @ Rotation.from_euler("z", 2.0 * _law(t, 0.3, 1.4)[:, None]).as_matrix()
    T = np.tile(np.eye(4), (t.shape[0], 1, 1))
    T[:, :3, :3] = R
    T[:, :3, 3] = _origin(t, scale)
    return T


def _reference(
    t: NDArray[np.float64], tilt: float, scale: float = 1.0
) -> NDArray[np.float64]:
    """Rod direction u (n, 3), world axes; the analytic motion sampled 4x finer."""
    g, ln, d, c = C.g, M.length, M.pivot_height, 2.0 * M.zeta * M.omega
    tf = np.linspace(t[0], t[-1], 4 * (t.shape[0] - 1) + 1)
    a_s = CubicSpline(tf, _axis(tf, tilt), axis=0)
    o_s = CubicSpline(tf, _origin(tf, scale), axis=0)
    ad_s, add_s, odd_s = a_s.derivative(1), a_s.derivative(2), o_s.derivative(2)

    def rhs(tt: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        u, ud = y[:3], y[3:]
        a, ad = a_s(tt), ad_s(tt)
        F = (-g * ZW - odd_s(tt) - d * add_s(tt)) / ln - c * (
            ud - np.cross(np.cross(a, ad), u)
        )
        udd = F - (u @ F) * u - (ud @ ud) * u
        udd -= 50.0 * (u @ ud) * u + 400.0 * (u @ u - 1.0) * u
        return np.concatenate([ud, udd])

    y0 = np.concatenate([-ZW, np.zeros(3)])
    sol = solve_ivp(
        rhs,
        (t[0], t[-1]),
        y0,
        method="DOP853",
        t_eval=t,
        rtol=1e-9,
        atol=1e-11,
        max_step=4e-3,
    )
    assert sol.success
    return np.asarray(sol.y[:3].T, dtype=np.float64)


def _eta_vec(u: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    ua = np.sum(u * a, axis=1)
    return np.asarray(C.radius * (u - ua[:, None] * a) / (-ua)[:, None])


@pytest.fixture(scope="module")
def case() -> dict[str, NDArray[np.float64]]:
    t = np.arange(0.0, 3.0 + 1e-9, DT)
    T = _poses(t, np.radians(15.0))
    return {"t": t, "T": T, "u": _reference(t, np.radians(15.0))}


def test_p6d_is_the_world_pendulum_on_a_turning_tilt(case: dict) -> None:
    t, T, u = case["t"], case["T"], case["u"]
    m = motion_from_ee(t, T)
    r = predict(m, C, "P6D")
    a = T[:, :3, 2]
    ev = _eta_vec(u, a)
    assert 1e3 * np.linalg.norm(ev, axis=1).max() > 5.0  # a real sloshing case
    np.testing.assert_allclose(r.eta, np.linalg.norm(ev, axis=1), atol=2e-5)
    phy, phx = r.states[:, 0], r.states[:, 1]
    uf = np.stack(
        [np.sin(phy) * np.cos(phx), np.sin(phx), -np.cos(phy) * np.cos(phx)], 1
    )
    u6 = np.einsum("nij,nj->ni", m.frame, uf)
    np.testing.assert_allclose(_eta_vec(u6, a), ev, atol=2e-5)


def test_multimode_mode1_is_the_linear_pendulum_at_small_tilt() -> None:
    t = np.arange(0.0, 3.0 + 1e-9, DT)
    tilt = np.radians(2.0)
    T = _poses(t, tilt, 0.1)  # small translation too
    u = _reference(t, tilt, 0.1)
    m = motion_from_ee(t, T)
    r = predict(m, C, "multimode", n_modes=1)
    a = T[:, :3, 2]
    q = np.zeros((t.shape[0], 3))
    q[:, :2] = r.states[:, :2]
    qw = np.einsum("nij,nj->ni", m.frame, q)
    ua = np.sum(u * a, axis=1)
    qref = M.length * (u - ua[:, None] * a)
    scale = np.linalg.norm(qref, axis=1).max()
    assert np.linalg.norm(qw - qref, axis=1).max() < 0.01 * scale


def test_direction_is_the_world_azimuth_after_a_turning_tilt(case: dict) -> None:
    t, T, u = case["t"], case["T"], case["u"]
    m = motion_from_ee(t, T)
    ev = _eta_vec(u, T[:, :3, 2])
    late = (t > 2.6) & (np.linalg.norm(ev, axis=1) > 1e-4)  # upright again
    az_ref = np.arctan2(ev[late, 1], ev[late, 0])
    # P6D only: multimode's decaying crest is its own (3 modes, linear), not the
    # pendulum's; its world direction is pinned against the level liquid of a held,
    # precessing tilt in tests/optimize/test_verify_tilt.py
    r = predict(m, C, "P6D")
    err = np.degrees(np.abs(np.angle(np.exp(1j * (r.direction[late] - az_ref)))))
    assert err.max() < 0.5, err.max()
