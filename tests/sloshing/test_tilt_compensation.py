"""Physics of the general-orientation models (multimode, P6D) under tilt.

(a) A container whose axis follows the apparent gravity ``g - a`` of its liquid-mass
point hardly sloshes, on a lateral move and on a 180 deg arc where the tilt axis turns;
its upright twin sloshes as the potential-flow oscillators of §5 say (integrated here).
(b) A static tilt shows the level surface: ``R tan psi`` along the container axis.
(c) Spinning about its own axis excites nothing. (d) Turning the whole motion about the
world vertical changes no peak.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation
from scipy.special import jnp_zeros

from sloshlab.sloshing import Container, motion_from_ee, predict
from sloshlab.sloshing.motion import ContainerMotion

G = 9.80665
DT = 0.002
C = Container(radius=0.035, fill_height=0.049, n_modes=3)  # the lab's 2025 containers


def _law(t: NDArray[np.float64], t0: float, te: float) -> NDArray[np.float64]:
    """C4 rest-to-rest law s(t) in [0, 1] and its first four derivatives, shape (5, n)."""
    tau = np.clip((t - t0) / te, 0.0, 1.0)
    poly = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
    out = [poly(tau)]
    for k in range(1, 5):
        poly = poly.deriv()
        inside = (t > t0) & (t < t0 + te)
        out.append(np.where(inside, poly(tau), 0.0) / te**k)
    return np.array(out)


def _swing(axis: NDArray[np.float64]) -> NDArray[np.float64]:
    """Smallest rotations taking z to ``axis`` (n, 3)."""
    z = np.array([0.0, 0.0, 1.0])
    rot = np.cross(z, axis)
    ang = np.arctan2(np.linalg.norm(rot, axis=1), axis[:, 2])
    nrm = np.linalg.norm(rot, axis=1, keepdims=True)
    rv = np.where(nrm > 0, rot / np.where(nrm > 0, nrm, 1.0), 0.0) * ang[:, None]
    return np.asarray(Rotation.from_rotvec(rv).as_matrix(), dtype=np.float64)


def _poses(
    p: NDArray[np.float64],
    acc: NDArray[np.float64],
    yaw: NDArray[np.float64],
    lever: float,
    compensate: bool,
) -> NDArray[np.float64]:
    """Container-bottom poses: the point ``lever`` up the axis follows ``p``; the axis
    follows ``acc + g z`` when compensated, else stays vertical; yaw about the axis."""
    n = p.shape[0]
    if compensate:
        axis = acc + np.array([0.0, 0.0, G])
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    else:
        axis = np.tile([0.0, 0.0, 1.0], (n, 1))
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = _swing(axis) @ Rotation.from_euler("z", yaw[:, None]).as_matrix()
    T[:, :3, 3] = p - lever * axis
    return T


def _line(t: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    s = _law(t, 0.5, 0.8)
    d = np.array([0.8, 0.6, 0.0]) * 0.4  # 0.4 m along a horizontal direction
    return s[0][:, None] * d, s[2][:, None] * d, np.zeros_like(t)


def _arc(t: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """A 180 deg arc of radius 0.4 m in 1.84 s (the lab's arc duration), yaw = arc
    angle: the tangential and centripetal accelerations turn the tilt axis."""
    s = _law(t, 0.5, 1.84)
    r = 0.4
    th, thd, thdd = np.pi * s[0], np.pi * s[1], np.pi * s[2]
    c, sn = np.cos(th), np.sin(th)
    p = np.stack([r * c, r * sn, 0.1 * s[0]], axis=1)
    acc = np.stack(
        [
            r * (-sn * thdd - c * thd**2),
            r * (c * thdd - sn * thd**2),
            0.1 * s[2],
        ],
        axis=1,
    )
    return p, acc, th


def _levers() -> dict[str, float]:
    m = C.mode(1)
    return {"multimode": m.mass_height, "P6D": m.pivot_height - m.length}


def _run(model: str, motion: ContainerMotion) -> NDArray[np.float64]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no tilt warning for these two models
        return predict(motion, C, model, extend=1.0).eta


def _modes_sec5(
    t: NDArray[np.float64], acc: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Wall height of an upright container from §5, integrated here (3 modes)."""
    xi = jnp_zeros(1, 3)
    R, h = C.radius, C.fill_height
    w = np.sqrt(G * xi / R * np.tanh(xi * h / R))
    cn = 2 * R / (xi**2 - 1)
    zeta = np.array([m.zeta for m in C.modes[:3]])

    def f(tt: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        ax, ay, az = (np.interp(tt, t, acc[:, k]) for k in range(3))
        eta, deta = x[:6].reshape(3, 2), x[6:].reshape(3, 2)
        dd = (
            -2 * zeta[:, None] * w[:, None] * deta
            - (w**2 * (1 + az / G))[:, None] * eta
            - (w**2 / G * cn)[:, None] * np.array([ax, ay])
        )
        return np.concatenate([deta.ravel(), dd.ravel()])

    sol = solve_ivp(f, (t[0], t[-1]), np.zeros(12), t_eval=t, max_step=DT, rtol=1e-8)
    walls = sol.y[:6].reshape(3, 2, -1).sum(axis=0)
    return np.asarray(np.hypot(walls[0], walls[1]), dtype=np.float64)


@pytest.mark.parametrize("path", [_line, _arc], ids=["line", "arc"])
@pytest.mark.parametrize("model", ["multimode", "P6D"])
def test_perfect_tilt_compensation_removes_the_sloshing(
    path: object, model: str
) -> None:
    t = np.arange(0.0, 3.0, DT)
    p, acc, yaw = path(t)  # type: ignore[operator]
    lever = _levers()[model]
    comp = motion_from_ee(t, _poses(p, acc, yaw, lever, True))
    plain = motion_from_ee(t, _poses(p, acc, yaw, lever, False))
    if path is _arc:  # the tilt axis turns: the one-axis models would drop a part
        tilt_dirs = np.cross([0.0, 0.0, 1.0], comp.orientation[:, :, 2])  # type: ignore[index]
        big = np.linalg.norm(tilt_dirs, axis=1) > 0.05
        az = np.unwrap(np.arctan2(tilt_dirs[big, 1], tilt_dirs[big, 0]))
        assert np.ptp(az) > 1.0
    peak_comp = float(np.max(_run(model, comp)))
    peak_plain = float(np.max(_run(model, plain)))
    assert peak_plain > 0.005  # the twin sloshes by centimetres
    assert peak_comp < 0.05 * peak_plain, (peak_comp, peak_plain)
    if model == "multimode":  # the twin is the §5 oscillators, integrated here
        ref = _modes_sec5(t, acc)
        eta = _run(model, plain)[: t.size]
        assert float(np.max(eta)) == pytest.approx(float(np.max(ref)), rel=2e-3)


@pytest.mark.parametrize("model", ["multimode", "P6D"])
def test_a_static_tilt_shows_the_level_surface(model: str) -> None:
    # tilt 20 deg about a horizontal axis, slowly (4 s), then hold: the liquid is level,
    # i.e. R tan(psi) along the container axis (multimode: the part of the level plane
    # its N modes carry, sum 2/(xi_n^2 - 1) over n <= N)
    t = np.arange(0.0, 6.0, DT)
    psi = np.radians(20.0) * _law(t, 0.0, 4.0)[0]
    axis = np.array([np.cos(1.1), np.sin(1.1), 0.0])
    T = np.tile(np.eye(4), (t.size, 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(psi[:, None] * axis).as_matrix()
    eta = _run(model, motion_from_ee(t, T))
    level = C.radius * np.tan(np.radians(20.0))
    if model == "multimode":
        xi = jnp_zeros(1, C.n_modes)
        level *= float(np.sum(2.0 / (xi**2 - 1.0)))
    assert float(np.mean(eta[t.size - 250 : t.size])) == pytest.approx(level, rel=5e-3)


@pytest.mark.parametrize("model", ["multimode", "P6D"])
def test_a_spin_about_the_container_axis_excites_nothing(model: str) -> None:
    t = np.arange(0.0, 2.0, DT)
    T = np.tile(np.eye(4), (t.size, 1, 1))
    spin = Rotation.from_euler("z", (3.0 * t)[:, None])
    T[:, :3, :3] = spin.as_matrix()
    assert float(np.max(np.abs(_run(model, motion_from_ee(t, T))))) < 1e-12
    # tilted by 15 deg (held), spinning about its own tilted axis: the same as held
    tilt = Rotation.from_rotvec([0.0, np.radians(15.0), 0.0])
    T[:, :3, :3] = (tilt * spin).as_matrix()
    held = T.copy()
    held[:, :3, :3] = tilt.as_matrix()
    a = _run(model, motion_from_ee(t, T))
    b = _run(model, motion_from_ee(t, held))
    assert float(np.max(b)) > 0.005  # the liquid starts level with the container
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


_T = np.arange(0.0, 2.6, DT)
_P, _ACC, _YAW = _arc(_T)


@settings(max_examples=8, deadline=None)
@given(
    beta=st.floats(-np.pi, np.pi),
    lean=st.floats(0.0, 1.0),
    model=st.sampled_from(["multimode", "P6D"]),
)
def test_turning_the_whole_motion_about_the_vertical_changes_no_peak(
    beta: float, lean: float, model: str
) -> None:
    # a partly compensated arc (axis between vertical and g - a), turned by beta
    axis = (_ACC + np.array([0.0, 0.0, G])) * lean + np.array([0.0, 0.0, G]) * (
        1 - lean
    )
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    T = np.tile(np.eye(4), (_T.size, 1, 1))
    T[:, :3, :3] = _swing(axis) @ Rotation.from_euler("z", _YAW[:, None]).as_matrix()
    T[:, :3, 3] = _P - 0.03 * axis
    Rz = np.eye(4)
    Rz[:3, :3] = Rotation.from_euler("z", beta).as_matrix()
    a = _run(model, motion_from_ee(_T, T))
    b = _run(model, motion_from_ee(_T, Rz @ T))
    assert float(np.max(b)) == pytest.approx(float(np.max(a)), rel=1e-9, abs=1e-12)
