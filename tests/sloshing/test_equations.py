"""Right-hand sides against an independent numerical Lagrangian (d'Alembert) derivation.

For each nonlinear model the position of the sloshing mass (or pendulum bob) in the world
frame is written down from its definition; the equations of motion are then built
numerically: ``J^T (J q'' + b - g) + dV/dq / m + 2 zeta w J_rel^T J_rel q' = 0`` with
``J = dr/dq`` and ``b = d^2 r(q + q' s, t + s)/ds^2`` by finite differences. Nothing
here uses the model equations.
"""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.frames import rot_x, rot_y, rot_z
from sloshlab.sloshing.integrate import MODEL_IDS, rhs

G = 9.80665
W = 19.149
ZETA = 0.02
L = G / W**2
ALPHA = 0.58 / 0.049**2
WEXP = 2.0


def _O(t: float) -> np.ndarray:
    return np.array(
        [0.3 * np.sin(1.3 * t), 0.2 * np.cos(0.7 * t), 0.1 * np.sin(2.0 * t)]
    )


def _Odd(t: float) -> np.ndarray:
    return np.array(
        [
            -0.3 * 1.69 * np.sin(1.3 * t),
            -0.2 * 0.49 * np.cos(0.7 * t),
            -0.1 * 4.0 * np.sin(2.0 * t),
        ]
    )


def _yaw(t: float) -> tuple[float, float, float]:
    return (
        0.8 * np.sin(1.1 * t) + 0.3 * t,
        0.88 * np.cos(1.1 * t) + 0.3,
        -0.968 * np.sin(1.1 * t),
    )


def _tilt(t: float) -> tuple[float, float, float]:
    return 0.4 * np.sin(0.9 * t), 0.36 * np.cos(0.9 * t), -0.324 * np.sin(0.9 * t)


def _inputs(t: float) -> np.ndarray:
    th, ps = _yaw(t)[0], _tilt(t)[0]
    return np.array(
        [*_Odd(t), *_yaw(t), *_tilt(t), np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)]
    )


def _eom(pos, rel, V, q: np.ndarray, qd: np.ndarray, t: float) -> np.ndarray:
    n = q.size
    h = 1e-6
    J = np.empty((3, n))
    Jr = np.empty((3, n))
    dV = np.empty(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        J[:, i] = (pos(q + e, t) - pos(q - e, t)) / (2 * h)
        Jr[:, i] = (rel(q + e) - rel(q - e)) / (2 * h)
        dV[i] = (V(q + e) - V(q - e)) / (2 * h)
    s = 1e-4
    b = (pos(q + qd * s, t + s) - 2 * pos(q, t) + pos(q - qd * s, t - s)) / s**2
    gvec = np.array([0.0, 0.0, -G])
    M = J.T @ J
    rhs_ = -J.T @ (b - gvec) - dV - 2 * ZETA * W * Jr.T @ (Jr @ qd)
    return np.linalg.solve(M, rhs_)


def _params(H: float = 0.0, nl: float = 1.0, yaw_mode: float = 2.0) -> np.ndarray:
    p = np.zeros(12)
    p[:10] = (W, ZETA, G, L, ALPHA, WEXP, H, 0.0, yaw_mode, nl)
    return p


def _rhs(name: str, x: np.ndarray, t: float, p: np.ndarray) -> np.ndarray:
    out = np.empty(x.size)
    rhs(MODEL_IDS[name], t, x, _inputs(t), p, out)
    return out


STATES = [
    (np.array([0.012, -0.007]), np.array([0.05, 0.11])),
    (np.array([-0.02, 0.015]), np.array([-0.2, 0.03])),
    (np.array([0.004, 0.025]), np.array([0.09, -0.15])),
]


@pytest.mark.parametrize(("q", "qd"), STATES)
@pytest.mark.parametrize("t", [0.3, 1.7])
def test_smd_schoenflies_nonlinear_with_yaw(
    q: np.ndarray, qd: np.ndarray, t: float
) -> None:
    def pos(qq: np.ndarray, tt: float) -> np.ndarray:
        r2 = qq @ qq
        return _O(tt) + rot_z(_yaw(tt)[0]) @ np.array([qq[0], qq[1], r2 / (2 * L)])

    def rel(qq: np.ndarray) -> np.ndarray:
        return np.array([qq[0], qq[1], (qq @ qq) / (2 * L)])

    def V(qq: np.ndarray) -> float:
        return W**2 * ALPHA * (qq @ qq) ** WEXP / (2 * WEXP)

    ref = _eom(pos, rel, V, q, qd, t)
    x = np.array([*q, *qd, 0.0, 0.0])
    got = _rhs("smd_schoen", x, t, _params(yaw_mode=2.0))
    np.testing.assert_allclose(got[:2], qd)
    np.testing.assert_allclose(got[2:4], ref, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(("q", "qd"), STATES)
@pytest.mark.parametrize("t", [0.3, 1.7])
def test_smd_tilt_nonlinear_with_corrected_gyroscopic_term(
    q: np.ndarray, qd: np.ndarray, t: float
) -> None:
    H = 0.0318

    def pos(qq: np.ndarray, tt: float) -> np.ndarray:
        r2 = qq @ qq
        return _O(tt) + rot_y(_tilt(tt)[0]) @ np.array([qq[0], qq[1], H + r2 / (2 * L)])

    def rel(qq: np.ndarray) -> np.ndarray:
        return np.array([qq[0], qq[1], (qq @ qq) / (2 * L)])

    def V(qq: np.ndarray) -> float:
        return W**2 * ALPHA * (qq @ qq) ** WEXP / (2 * WEXP)

    ref = _eom(pos, rel, V, q, qd, t)
    got = _rhs("smd_tilt", np.array([*q, *qd]), t, _params(H=H))
    np.testing.assert_allclose(got[2:4], ref, rtol=1e-5, atol=1e-6)


ANGLES = [
    (np.array([0.21, -0.13]), np.array([0.5, 1.1])),
    (np.array([-0.4, 0.3]), np.array([-2.0, 0.3])),
    (np.array([0.05, 0.6]), np.array([0.9, -1.5])),
]


def _bob(qq: np.ndarray) -> np.ndarray:
    return rot_y(-qq[0]) @ rot_x(qq[1]) @ np.array([0.0, 0.0, -L])


@pytest.mark.parametrize(("q", "qd"), ANGLES)
@pytest.mark.parametrize("t", [0.3, 1.7])
def test_pendulum_yx_with_yaw(q: np.ndarray, qd: np.ndarray, t: float) -> None:
    def pos(qq: np.ndarray, tt: float) -> np.ndarray:
        return _O(tt) + rot_z(_yaw(tt)[0]) @ _bob(qq)

    ref = _eom(pos, _bob, lambda qq: 0.0, q, qd, t)
    got = _rhs("pend_yx_schoen", np.array([*q, *qd, 0.0, 0.0]), t, _params())
    np.testing.assert_allclose(got[2:4], ref, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize(("q", "qd"), ANGLES)
@pytest.mark.parametrize("t", [0.3, 1.7])
def test_pendulum_yx_tilting(q: np.ndarray, qd: np.ndarray, t: float) -> None:
    d = 0.0585

    def pos(qq: np.ndarray, tt: float) -> np.ndarray:
        return _O(tt) + rot_y(_tilt(tt)[0]) @ (np.array([0.0, 0.0, d]) + _bob(qq))

    ref = _eom(pos, _bob, lambda qq: 0.0, q, qd, t)
    got = _rhs("pend_yx_tilt", np.array([*q, *qd]), t, _params(H=d))
    np.testing.assert_allclose(got[2:4], ref, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize(("th", "thd"), [(0.2, 0.7), (-0.5, -1.2), (0.9, 0.1)])
@pytest.mark.parametrize("t", [0.3, 1.7])
@pytest.mark.parametrize(("d", "dx"), [(0.0, 0.0), (0.0585, 0.0), (0.0585, 0.012)])
def test_planar_tilting_pendulum_eq_2_6(
    th: float, thd: float, t: float, d: float, dx: float
) -> None:
    # the container axis is R_y(psi) z; the pivot sits at d along it and dx along the
    # container x axis; theta is the rod angle relative to the container axis.
    def rel(qq: np.ndarray) -> np.ndarray:
        return L * np.array([np.sin(qq[0]), 0.0, -np.cos(qq[0])])

    def pos(qq: np.ndarray, tt: float) -> np.ndarray:
        Ry = rot_y(_tilt(tt)[0])
        return _O(tt) + Ry @ (np.array([dx, 0.0, d]) + rel(qq))

    # planar: drop the y input, the model ignores it
    def O_planar(tt: float) -> np.ndarray:
        o = _O(tt)
        o[1] = 0.0
        return o

    def pos_planar(qq: np.ndarray, tt: float) -> np.ndarray:
        return pos(qq, tt) - _O(tt) + O_planar(tt)

    ref = _eom(pos_planar, rel, lambda qq: 0.0, np.array([th]), np.array([thd]), t)
    p = _params(H=d)
    p[10] = dx
    got = _rhs("pend_planar", np.array([th, thd]), t, p)
    np.testing.assert_allclose(got[1:], ref, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize(
    ("q", "qd"),
    [
        (np.array([0.3, 0.4]), np.array([0.5, -0.7])),
        (np.array([-0.6, 2.0]), np.array([-1.0, 0.2])),
    ],
)
def test_pendulum_zy_first_parametrisation(q: np.ndarray, qd: np.ndarray) -> None:
    def rel(qq: np.ndarray) -> np.ndarray:
        return rot_z(qq[1]) @ rot_y(-qq[0]) @ np.array([0.0, 0.0, -L])

    def pos(qq: np.ndarray, tt: float) -> np.ndarray:
        return _O(tt) + rel(qq)

    ref = _eom(pos, rel, lambda qq: 0.0, q, qd, 0.9)
    got = _rhs("pend_zy", np.array([*q, *qd]), 0.9, _params())
    np.testing.assert_allclose(got[2:4], ref, rtol=1e-5, atol=1e-5)
