"""Two-axis tilt: the twist-free frame, and multimode / P6D reduce to the verified forms.

The reference equations are written here from ``sloshing_models.md`` (§4.2 ``odeTiltP``,
§4.3 ``odeSchoenP``, §5 and the one-axis multimode form of issue 4), not taken from the
code under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from sloshlab.sloshing import Container, motion_from_arrays, motion_from_ee, predict
from sloshlab.sloshing._specs import _params, _spec
from sloshlab.sloshing.models.multimode import rhs_multimode
from sloshlab.sloshing.models.pendulum_spatial import rhs_pend_6d

G = 9.80665


def _one_axis_multimode(
    x: NDArray[np.float64], u: NDArray[np.float64], p: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The one-axis multimode form (tilt ``psi`` about the model y axis), as printed."""
    n, g = int(p[0]), p[1]
    ax, ay, az, psd, psdd, cp, sp = u[0], u[1], u[2], u[7], u[8], u[11], u[12]
    out = np.empty(4 * n)
    for i in range(n):
        w, z, H = p[2 + 4 * i], p[3 + 4 * i], p[4 + 4 * i]
        gax = (g + az) * cp + ax * sp - psd**2 * H
        qx, qy, vx, vy = x[2 * i], x[2 * i + 1], x[2 * n + 2 * i], x[2 * n + 2 * i + 1]
        out[2 * i], out[2 * i + 1] = vx, vy
        out[2 * n + 2 * i] = (
            -2 * z * w * vx
            + (-(w * w / g) * gax + psd**2) * qx
            - H * psdd
            - (ax * cp - az * sp)
            + g * sp
        )
        out[2 * n + 2 * i + 1] = -2 * z * w * vy - (w * w / g) * gax * qy - ay
    return out


def test_multimode_reduces_to_the_one_axis_form_for_a_fixed_axis() -> None:
    rng = np.random.default_rng(7)
    c = Container(n_modes=4)
    p, _ = _params(_spec("multimode"), c)
    for _ in range(20):
        n = 8
        axis = np.append(rng.normal(size=2), 0.0)
        m = motion_from_arrays(
            np.arange(n) * 0.002,
            rng.normal(scale=5.0, size=(n, 3)),
            tilt=rng.uniform(-1.0, 1.0, n),
            tilt_rate=rng.normal(scale=3.0, size=n),
            tilt_acc=rng.normal(scale=30.0, size=n),
            yaw_rate=rng.normal(size=n),
            tilt_axis=axis,
        )
        U = m.model_inputs()
        for k in range(n):
            x = rng.normal(scale=0.01, size=16)
            out = np.empty(16)
            rhs_multimode(0.0, x, U[k], p, out)
            ref = _one_axis_multimode(x, U[k], p)
            np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12)


def test_multimode_upright_is_the_potential_flow_oscillator() -> None:
    # §5: a_n'' + 2 zeta w a_n' + w^2 (1 + az/g) a_n = -(w^2/g) c_n a_x, a_n = gamma q
    rng = np.random.default_rng(3)
    c = Container(n_modes=3)
    p, _ = _params(_spec("multimode"), c)
    acc = rng.normal(scale=4.0, size=(6, 3))
    U = motion_from_arrays(
        np.arange(6) * 0.002, acc, yaw_rate=np.ones(6)
    ).model_inputs()
    x = rng.normal(scale=0.01, size=12)
    out = np.empty(12)
    for k in range(6):
        rhs_multimode(0.0, x, U[k], p, out)
        for i in range(3):
            w, z = p[2 + 4 * i], p[3 + 4 * i]
            for j, a in ((0, acc[k, 0]), (1, acc[k, 1])):
                q, v = x[2 * i + j], x[6 + 2 * i + j]
                ref = -2 * z * w * v - w * w * (1 + acc[k, 2] / G) * q - a
                assert out[6 + 2 * i + j] == pytest.approx(ref, rel=1e-12, abs=1e-12)


def _smooth_rotation(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """A smooth 3-D rotation history: yaw 180 deg, a turning tilt up to ~25 deg."""
    s = 0.5 - 0.5 * np.cos(np.pi * np.clip(t / t[-1], 0, 1))
    yaw = np.pi * s
    tx = 0.35 * np.sin(2 * np.pi * s)
    ty = 0.25 * np.sin(np.pi * s) ** 2
    rot = Rotation.from_euler("z", yaw[:, None]) * Rotation.from_euler(
        "xy", np.c_[tx, ty]
    )
    return np.asarray(rot.as_matrix(), dtype=np.float64)


def test_the_frame_does_not_spin_about_the_container_axis() -> None:
    t = np.arange(0.0, 2.0, 0.002)
    T = np.tile(np.eye(4), (t.size, 1, 1))
    T[:, :3, :3] = _smooth_rotation(t)
    m = motion_from_ee(t, T)
    assert m.frame is not None and m.frame_rate is not None and m.frame_acc is not None
    Q = m.frame
    np.testing.assert_allclose(Q[:, :, 2], T[:, :3, 2], atol=1e-15)
    np.testing.assert_allclose(
        np.swapaxes(Q, 1, 2) @ Q, np.tile(np.eye(3), (t.size, 1, 1)), atol=1e-12
    )
    # angular velocity of the frame by central differences: W = vee(Q^T Q') (frame axes)
    dQ = (Q[2:] - Q[:-2]) / (2 * 0.002)
    M = np.swapaxes(Q[1:-1], 1, 2) @ dQ
    w = np.stack([M[:, 2, 1], M[:, 0, 2], M[:, 1, 0]], axis=1)
    inner = slice(10, -10)
    # no spin about the axis (the check itself errs by O(dt^2): 3e-5 at 2 ms, |W| ~ 2)
    assert np.max(np.abs(w[inner, 2])) < 1e-4
    np.testing.assert_allclose(w[inner, :2], m.frame_rate[1:-1][inner], atol=2e-4)
    # and the frame acceleration is the derivative of the frame rate
    dw = (m.frame_rate[2:] - m.frame_rate[:-2]) / (2 * 0.002)
    np.testing.assert_allclose(dw[inner], m.frame_acc[1:-1][inner], atol=1e-3)
    # the container spins (yaw 180 deg) but the frame does not follow that spin
    assert abs(m.yaw[-1] - m.yaw[0]) > 3.0


def test_a_fixed_axis_tilt_from_poses_gives_the_one_axis_inputs() -> None:
    t = np.arange(0.0, 2.0, 0.002)
    psi = 0.4 * np.sin(np.pi * t / 2.0) ** 2
    axis = np.array([np.cos(0.7), np.sin(0.7), 0.0])
    T = np.tile(np.eye(4), (t.size, 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(psi[:, None] * axis).as_matrix()
    T[:, 0, 3] = 0.1 * t**3
    m = motion_from_ee(t, T)
    assert m.frame is not None
    general = m.model_inputs()
    fixed = type(m)(
        **{
            **{f: getattr(m, f) for f in m.__dataclass_fields__},
            "frame": None,
            "frame_rate": None,
            "frame_acc": None,
        }
    ).model_inputs()
    np.testing.assert_allclose(general[:, :13], fixed[:, :13], rtol=0, atol=0)
    np.testing.assert_allclose(general[:, 13:21], fixed[:, 13:21], atol=1e-9)
    np.testing.assert_allclose(general[:, 21:], fixed[:, 21:], atol=1e-6)


# --- P6D against the printed odeTiltP and odeSchoenP --------------------------------


def _odetiltp(
    x: NDArray[np.float64],
    ax: float,
    ay: float,
    az: float,
    psi: float,
    psd: float,
    psdd: float,
    w: float,
    zeta: float,
    d: float,
) -> NDArray[np.float64]:
    """``odeTiltP`` as printed in sloshing_models.md §4.2."""
    l = G / w**2
    phy, phx, vy, vx = x
    cx, sx = np.cos(phx), np.sin(phx)
    cy, sy = np.cos(phy), np.sin(phy)
    ddy = (
        -2 * zeta * w * cx * vy
        - np.cos(psi - phy) * ax / l
        + np.sin(psi - phy) * (az + G) / l
        + (l * cx - d * cy) * psdd / l
        - 2 * sx * vx * (psd - vy)
        + d / l * sy * psd**2
    ) / cx
    ddx = (
        -2 * zeta * w * vx
        - sx * np.sin(psi - phy) * ax / l
        - sx * np.cos(psi - phy) * (az + G) / l
        - cx * ay / l
        - sx * (l * cx - d * cy) * psd**2 / l
        + d / l * sx * sy * psdd
        - sx * cx * vy**2
        + 2 * sx * cx * psd * vy
    )
    return np.array([vy, vx, ddy, ddx])


def test_p6d_is_odetiltp_for_a_fixed_tilt_axis() -> None:
    c = Container()
    p, _ = _params(_spec("P6D"), c)
    w, zeta, d = p[0], p[1], p[6]
    dt = 0.001
    t = np.arange(0.0, 1.5, dt)

    def inputs(tt: float) -> tuple[float, float, float, float, float, float]:
        a = 2.0 * np.pi
        ax = 3.0 * np.sin(a * tt)
        ay = 1.5 * np.sin(2 * a * tt)
        az = 1.0 * np.cos(a * tt) - 1.0
        psi = 0.3 * np.sin(a * tt)
        return ax, ay, az, psi, 0.3 * a * np.cos(a * tt), -0.3 * a * a * np.sin(a * tt)

    I = np.array([inputs(tt) for tt in t])
    m = motion_from_arrays(
        t, I[:, :3], tilt=I[:, 3], tilt_rate=I[:, 4], tilt_acc=I[:, 5]
    )
    res = predict(m, c, "P6D", height="rad")
    sol = solve_ivp(
        lambda tt, x: _odetiltp(x, *inputs(tt), w, zeta, d),
        (0.0, t[-1]),
        np.zeros(4),
        t_eval=t,
        rtol=1e-10,
        atol=1e-12,
    )
    np.testing.assert_allclose(res.states[:, :2], sol.y[:2].T, atol=2e-6)
    assert np.max(np.abs(sol.y[0])) > 0.1  # a real excitation


def _odeschoenp(
    x: NDArray[np.float64],
    ax: float,
    ay: float,
    az: float,
    th: float,
    thd: float,
    thdd: float,
    w: float,
    zeta: float,
) -> NDArray[np.float64]:
    """``odeSchoenP`` (nonlinear, frame yawing with ``th``) as printed in sloshing_models
    §4.3 / the verified form in the pendulum docstring."""
    l = G / w**2
    phy, phx, vy, vx = x
    cx, sx = np.cos(phx), np.sin(phx)
    cy, sy = np.cos(phy), np.sin(phy)
    c, s = np.cos(th), np.sin(th)
    geff = w * w + az / l
    ddy = (
        -2 * zeta * w * cx * vy
        - geff * sy
        - cy * (c * ax + s * ay) / l
        + 2 * sx * vy * vx
        + cy * sx * thdd
        + cy * cx * (sy * thd**2 + 2 * thd * vx)
    ) / cx
    ddx = (
        -2 * zeta * w * vx
        + (c * sx * sy + s * cx) * ax / l
        + (s * sx * sy - c * cx) * ay / l
        - sx * cy * geff
        - cx * sx * vy**2
        - sy * thdd
        + cx * cy**2 * sx * thd**2
        - 2 * cx**2 * cy * thd * vy
    )
    return np.array([vy, vx, ddy, ddx])


def _bob(phy: NDArray[np.float64], phx: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.stack(
        [np.sin(phy) * np.cos(phx), np.sin(phx), -np.cos(phy) * np.cos(phx)], axis=-1
    )


@pytest.mark.parametrize("yawing_frame", [False, True])
def test_p6d_is_odeschoenp_for_an_upright_container(yawing_frame: bool) -> None:
    # upright container on an offset-axis rotation (RotDec-like), yaw 270 deg. P6D's
    # frame does not yaw (thl = 0: odeSchoenP is then PYX). With the frame yawing with
    # the container (thl = th), odeSchoenP describes the same undamped pendulum in other
    # coordinates: the bob's world direction must agree.
    c = Container()
    p, _ = _params(_spec("P6D"), c)
    w = p[0]
    zeta = 1e-12 if yawing_frame else p[1]  # undamped when the frames differ
    dt = 0.001
    t = np.arange(0.0, 2.0, dt)
    r = 0.2

    def state(tt: float) -> tuple[float, float, float]:
        a = 1.5 * np.pi
        s = tt / 2.0 - np.sin(2 * np.pi * tt / 2.0) / (2 * np.pi)
        sd = 0.5 - 0.5 * np.cos(np.pi * tt)
        sdd = 0.5 * np.pi * np.sin(np.pi * tt)
        return a * s, a * sd, a * sdd

    def acc(tt: float) -> tuple[float, float, float]:
        th, thd, thdd = state(tt)
        # O on a circle of radius r about the origin: x = r sin th, y = r cos th - r
        ax = r * (np.cos(th) * thdd - np.sin(th) * thd**2)
        ay = r * (-np.sin(th) * thdd - np.cos(th) * thd**2)
        return ax, ay, 0.0

    A = np.array([acc(tt) for tt in t])
    S = np.array([state(tt) for tt in t])
    m = motion_from_arrays(t, A, yaw=S[:, 0], yaw_rate=S[:, 1], yaw_acc=S[:, 2])
    res = predict(m, Container(zeta=zeta) if yawing_frame else c, "P6D")

    def f(tt: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        th = state(tt) if yawing_frame else (0.0, 0.0, 0.0)
        return _odeschoenp(x, *acc(tt), *th, w, zeta)

    sol = solve_ivp(f, (0.0, t[-1]), np.zeros(4), t_eval=t, rtol=1e-10, atol=1e-12)
    ref = _bob(sol.y[0], sol.y[1])
    if yawing_frame:
        ref = np.einsum(
            "nij,nj->ni", Rotation.from_euler("z", S[:, :1]).as_matrix(), ref
        )
    got = _bob(res.states[:, 0], res.states[:, 1])
    np.testing.assert_allclose(got, ref, atol=5e-6)
    assert np.max(np.abs(got[:, :2])) > 0.05


def test_the_frame_models_read_only_the_frame_inputs() -> None:
    # multimode and P6D take their inputs from the twist-free frame columns only (the
    # integrator interpolates only those at the half steps for them)
    rng = np.random.default_rng(1)
    for rhs, model, n in ((rhs_pend_6d, "P6D", 4), (rhs_multimode, "multimode", 12)):
        p, _ = _params(_spec(model), Container())
        u = rng.normal(size=23)
        v = u.copy()
        v[:13] = rng.normal(size=13)
        x = rng.normal(scale=0.2, size=n)
        a, b = np.empty(n), np.empty(n)
        rhs(0.0, x, u, p, a)
        rhs(0.0, x, v, p, b)
        np.testing.assert_array_equal(a, b)


def test_a_motion_without_its_frame_falls_back_to_the_fixed_axis_and_says_so() -> None:
    import dataclasses
    import warnings

    t = np.arange(0.0, 2.0, 0.002)
    T = np.tile(np.eye(4), (t.size, 1, 1))
    T[:, :3, :3] = _smooth_rotation(t)
    m = motion_from_ee(t, T)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        full = predict(m, Container(), "multimode")
    bare = dataclasses.replace(m, frame=None, frame_rate=None, frame_acc=None)
    with pytest.warns(UserWarning, match="perpendicular to its tilt axis"):
        one_axis = predict(bare, Container(), "multimode")
    assert abs(one_axis.peak - full.peak) > 1e-4  # the dropped part matters here
