"""Tilt compensation of a tray motion (thesis eqs. 2.30-2.31, S7 eqs. 13-15).

The tray is tilted so that its axis (tray ``z``) lies along ``a - g`` (``g`` the
gravity vector, pointing down): the apparent gravity ``g - a`` of the compensation
point is then normal to the tray, and a liquid whose pendulum mass sits at that point
feels no lateral load. The tilt is a rotation about the horizontal axis ``z x a_h``, so
the pose's yaw (its twist about the vertical) is the desired one, as in S7's
``R = R_z(gamma) R_z(alpha) R_y(beta) R_z(-alpha)``; with a compensation factor ``k``
the tilt angle is ``k * atan(|a_h| / (g + a_z))``.

Compensation point
------------------
The rotation centre is the centroid of the containers' first-mode pendulum masses
(tray frame: the mean container position, at the mean sloshing-mass height above the
tray): S7 section IV-A says the compensation is exact only if the rotation centre is
the pendulum mass. Rotating about it leaves its path unchanged, so ``a`` (the nominal
motion's acceleration of that point) is also its acceleration in the tilted motion:
no fixed point is needed. For a container away from the point the yaw-rate terms
(centripetal, tangential) are not compensated; the models see them through the poses.

Smoothness
----------
A continuous orientation with bounded wrist acceleration needs ``a`` to be C1 with a
bounded second derivative; a knot law has jumps in ``s_ddot``. The acceleration is
therefore smoothed by two centred moving averages of ``smoothing`` seconds each (a
triangle of half-width ``smoothing``): C1, no phase lag. The smoothed acceleration
starts ``smoothing`` seconds before the translation and ends as long after it, so the
caller prepends that lead (the tray tilts first) and counts both in the duration.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.frames import matrices_from_rotvecs
from sloshlab.robots.model import RobotModel
from sloshlab.sloshing.tray import Tray

__all__ = [
    "compensation_point",
    "smooth_acceleration",
    "smoothing_samples",
    "tilt_rotations",
    "tilted_joints",
    "tilted_poses",
]

#: Standard gravity [m/s^2] (the models' default).
G = 9.80665


def compensation_point(tray: Tray) -> NDArray[np.float64]:
    """Centroid of the containers' first-mode sloshing masses in the tray frame [m].

    Parameters
    ----------
    tray : Tray

    Returns
    -------
    ndarray, shape (3,)
        Mean container position, ``z`` raised by the mean mode-1 mass height.
    """
    pos = np.array([c.position for c in tray.containers], dtype=np.float64)
    h = np.array([c.container.mode(1).mass_height for c in tray.containers])
    p = pos.mean(axis=0)
    p[2] += float(h.mean())
    return np.asarray(p, dtype=np.float64)


def smoothing_samples(smoothing: float, dt: float) -> int:
    """Width of each moving average in samples (odd, >= 1) for ``smoothing`` [s]."""
    w = int(round(smoothing / dt))
    return w + 1 if w % 2 == 0 else w


def smooth_acceleration(
    a: npt.ArrayLike, dt: float, smoothing: float
) -> NDArray[np.float64]:
    """Two centred moving averages of ``smoothing`` seconds along axis -2.

    Parameters
    ----------
    a : array-like, shape (..., n, 3)
        Acceleration samples [m/s^2]; zero (rest) outside the samples.
    dt : float
        Sample period [s].
    smoothing : float
        Width of each average [s]; 0 returns ``a``.

    Returns
    -------
    ndarray, shape (..., n, 3)
    """
    from scipy.ndimage import uniform_filter1d

    x = np.asarray(a, dtype=np.float64)
    if smoothing <= 0:
        return x.copy()
    w = smoothing_samples(smoothing, dt)
    for _ in range(2):
        x = uniform_filter1d(x, w, axis=-2, mode="constant", cval=0.0)
    return np.asarray(x, dtype=np.float64)


def tilt_rotations(
    a: npt.ArrayLike, factor: npt.ArrayLike = 1.0, *, g: float = G
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World-frame tilt that puts the tray axis along ``a - g`` (scaled by ``factor``).

    Parameters
    ----------
    a : array-like, shape (..., 3)
        Acceleration of the compensation point in the world frame (z up) [m/s^2].
    factor : float or array-like broadcasting against ``a[..., 0]``, optional
        Compensation factor in [0, 1]: the fraction of the full tilt angle.
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotations about the horizontal axis ``z x a_h``; left-multiply the nominal
        orientation (``R @ R_nominal``) to keep its yaw.
    angle : ndarray, shape (...)
        Tilt angle [rad].

    Raises
    ------
    ConfigError
        ``factor`` outside [0, 1], or ``g + a_z <= 0`` somewhere (the apparent
        gravity points up: no tilt compensates it).
    """
    k = np.asarray(factor, dtype=np.float64)
    if not bool((np.isfinite(k) & (k >= 0.0) & (k <= 1.0)).all()):
        msg = f"tilt factor must be in [0, 1], got {factor!r}"
        raise ConfigError(msg)
    av = np.asarray(a, dtype=np.float64)
    ah = np.linalg.norm(av[..., :2], axis=-1)
    vert = g + av[..., 2]
    if not bool((vert > 0).all()):
        i = int(np.argmin(vert.reshape(-1)))
        msg = (
            f"tilt compensation: sample {i} has a downward acceleration of "
            f"{-av.reshape(-1, 3)[i, 2]:.3f} m/s^2 >= g; the apparent gravity points up"
        )
        raise ConfigError(msg)
    angle = k * np.arctan2(ah, vert)
    axis = np.zeros_like(av)
    safe = ah > 1e-12
    denom = np.where(safe, ah, 1.0)
    axis[..., 0] = np.where(safe, -av[..., 1] / denom, 0.0)
    axis[..., 1] = np.where(safe, av[..., 0] / denom, 0.0)
    R = matrices_from_rotvecs(axis * angle[..., None])
    return R, np.asarray(angle, dtype=np.float64)


def tilted_poses(
    tcp2world: npt.ArrayLike,
    dt: float,
    point: npt.ArrayLike,
    factor: npt.ArrayLike,
    smoothing: float,
    *,
    pivot: npt.ArrayLike | None = None,
    g: float = G,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Tilt-compensated tray poses about the compensation point.

    Parameters
    ----------
    tcp2world : array-like, shape (..., n, 4, 4)
        Nominal tray poses on a uniform grid; rest (constant) at both ends for at
        least ``smoothing`` seconds.
    dt : float
        Sample period [s].
    point : array-like, shape (3,)
        Compensation point in the tray frame [m] (:func:`compensation_point`).
    factor : float or array-like, shape (...) + (1,)
        Compensation factor in [0, 1] (one per motion: shape ``(m, 1)``).
    smoothing : float
        Width of each moving average [s].
    pivot : array-like, shape (3,), optional
        Rotation centre in the tray frame [m]; default ``point`` (exact
        compensation). Another pivot (e.g. the wrist centre, which spares the arm)
        keeps its own nominal path instead, and the compensation point then moves
        off its path by the tilt (the models see it).
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    poses : ndarray, shape (..., n, 4, 4)
        Tilted tray poses; the pivot keeps its nominal path.
    angle : ndarray, shape (..., n)
        Tilt angle [rad].
    ok : ndarray of bool, shape (...)
        False for a motion whose apparent gravity points up somewhere (its downward
        acceleration exceeds ``g``): no tilt compensates it, and it is left untilted.
    """
    T = np.asarray(tcp2world, dtype=np.float64)
    d = np.asarray(point, dtype=np.float64)
    R0 = T[..., :3, :3]
    pc = T[..., :3, 3] + R0 @ d
    acc = np.zeros_like(pc)
    acc[..., 1:-1, :] = (pc[..., 2:, :] - 2.0 * pc[..., 1:-1, :] + pc[..., :-2, :]) / (
        dt * dt
    )
    acc = smooth_acceleration(acc, dt, smoothing)
    ok = np.asarray((g + acc[..., 2] > 0).all(axis=-1), dtype=np.bool_)
    acc = np.where(ok[..., None, None], acc, 0.0)
    Rt, angle = tilt_rotations(acc, factor, g=g)
    R = Rt @ R0
    c = d if pivot is None else np.asarray(pivot, dtype=np.float64)
    pr = T[..., :3, 3] + R0 @ c
    out = T.copy()
    out[..., :3, :3] = R
    out[..., :3, 3] = pr - R @ c
    return out, angle, np.asarray(ok, dtype=np.bool_)


def tilted_joints(
    robot: RobotModel,
    flange2tcp: NDArray[np.float64],
    poses: NDArray[np.float64],
    q_nominal: NDArray[np.float64],
    dt: float,
    *,
    jump_speed_factor: float = 2.0,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Joints of tilted tray poses: per sample the IK branch nearest the nominal joints.

    The nominal joints are continuous, so the chosen branch is too unless the tilt
    crosses a singularity; that is checked: a step faster than ``jump_speed_factor``
    times v_max between samples, or a pose without an IK branch, marks the motion not
    ok. Joint limits are not applied here (the caller's kinematic check does).

    Parameters
    ----------
    robot : RobotModel
    flange2tcp : ndarray, shape (4, 4)
        TCP (tray centre) in the flange frame [m].
    poses : ndarray, shape (m, n, 4, 4)
        Tilted tray poses.
    q_nominal : ndarray, shape (m, n, 6)
        Joints of the nominal (untilted) poses [rad].
    dt : float
        Sample period [s].
    jump_speed_factor : float, optional
        As in :func:`sloshlab.robots.path.solve_path`.

    Returns
    -------
    q : ndarray, shape (m, n, 6)
        Joints [rad]; the nominal ones where a motion is not ok.
    ok : ndarray of bool, shape (m,)
    """
    from sloshlab.frames import invert_transforms
    from sloshlab.robots.kinematics import ik

    m, n = poses.shape[:2]
    flange = poses @ invert_transforms(flange2tcp)
    qb, valid = ik(robot, flange.reshape(-1, 4, 4), strict=False)
    qb = qb.reshape(m, n, 8, 6)
    valid = valid.reshape(m, n, 8)
    qn = q_nominal[..., None, :]
    two_pi = 2.0 * math.pi
    x = np.where(valid[..., None], qb, 0.0)
    cand = x + two_pi * np.rint((qn - x) / two_pi)
    dist = (np.abs(cand - qn) / robot.velocity_limits).max(axis=-1)
    dist = np.where(valid, dist, np.inf)
    best = np.argmin(dist, axis=-1)
    q = np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]
    reach = np.isfinite(np.take_along_axis(dist, best[..., None], axis=-1)[..., 0])
    step = (
        np.abs(np.diff(q, axis=1)) / (jump_speed_factor * robot.velocity_limits * dt)
    ).max(axis=(1, 2))
    ok = reach.all(axis=1) & (step <= 1.0)
    q = np.where(ok[:, None, None], q, q_nominal)
    return np.asarray(q, dtype=np.float64), np.asarray(ok, dtype=np.bool_)
