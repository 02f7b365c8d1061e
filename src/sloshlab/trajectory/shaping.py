"""Anti-sloshing shaping (thesis §2.2): the exponential filter and tilt compensation.

Exponential filter (eqs. 2.28-2.29), ``sigma = -zeta omega_n``, ``T = 2 pi / omega_d``:
its impulse response is a truncated exponential of length T with unit area, so its
zeros cancel the first sloshing mode. Discrete forms (``a = exp(sigma dt)``,
``N = round(T / dt)``):

* FIR: ``w_i = a^i / sum_j a^j``, i = 0..N-1;
* recursive: ``y[k] = a y[k-1] + b (u[k] - a^N u[k-N])``, ``b = (1 - a) / (1 - a^N)``.

They agree to 1e-12. Each axis is filtered separately with the same filter, unit DC gain,
and the shaped motion is longer by ``(N - 1) dt``.

Orientation compensation (eqs. 2.30-2.31): the container axis is aligned with the
apparent gravity ``(a_x, a_y, g + a_z)``; ``R = Rz(phi) Ry(-theta) Rz(-phi)``. The
yaw-aware form (reference §4.6) keeps a commanded yaw gamma: ``R = Rz(gamma) Rz(alpha)
Ry(beta) Rz(-alpha)`` with ``alpha = atan2(a_y, a_x) - gamma``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._liquid import WATER_NU, damping_ratio
from sloshlab._validation import check_finite, check_quaternions
from sloshlab.errors import ConfigError, ShapeError
from sloshlab.frames import (
    matrices_from_rotvecs,
    matrix_from_quat,
    quat_from_matrix,
    quat_from_yaw_tilt,
    rot_y,
    rot_z,
    unwrapped_rotvecs,
)
from sloshlab.trajectory.families import Motion
from sloshlab.trajectory.io import EETrajectory

__all__ = [
    "GRAVITY",
    "compensate_orientation",
    "exponential_filter",
    "exponential_filter_taps",
    "first_mode",
    "shape_ee_trajectory",
    "shape_motion",
    "tilt_compensation",
]

GRAVITY = 9.80665
#: First root of J1' (first antisymmetric sloshing mode of an upright cylinder).
XI_11 = 1.8411837813406593


def first_mode(
    radius: float,
    fill_height: float,
    *,
    kinematic_viscosity: float = WATER_NU,
    g: float = GRAVITY,
) -> tuple[float, float]:
    """Natural frequency and damping ratio of the first sloshing mode (eqs. 2.25-2.26).

    Parameters
    ----------
    radius : float
        Container radius R [m].
    fill_height : float
        Liquid height at rest h [m].
    kinematic_viscosity : float, optional
        nu [m^2/s] (default: the lab's water at 20 C, as ``Container``).

    Returns
    -------
    omega_n : float
        [rad/s], ``sqrt(g xi / R tanh(xi h / R))``.
    zeta : float
        Damping ratio [-] from :func:`sloshlab._liquid.damping_ratio`, the one damping
        formula shared with :class:`sloshlab.sloshing.Container` (Ibrahim 2005 form with
        the inner "1 +", as the lab code; 0.005144 for R = 49 mm, h = 80 mm).

    Examples
    --------
    >>> round(first_mode(0.049, 0.08)[0], 3)
    19.149
    """
    R = float(radius)
    h = float(fill_height)
    if not (math.isfinite(R) and R > 0 and math.isfinite(h) and h > 0):
        msg = f"radius and fill_height must be positive lengths in m, got {radius!r} and {fill_height!r}"
        raise ConfigError(msg)
    omega = math.sqrt(g * XI_11 / R * math.tanh(XI_11 * h / R))
    zeta = damping_ratio(R, h, xi=XI_11, nu=kinematic_viscosity, g=g)
    return omega, zeta


def _filter_params(omega_n: float, zeta: float, dt: float) -> tuple[float, int, float]:
    for val, nm in ((omega_n, "omega_n"), (dt, "dt")):
        if not (
            isinstance(val, int | float | np.floating)
            and math.isfinite(val)
            and val > 0
        ):
            msg = f"{nm} must be a positive finite number, got {val!r}"
            raise ConfigError(msg)
    if not (
        isinstance(zeta, int | float | np.floating)
        and math.isfinite(zeta)
        and 0 <= zeta < 1
    ):
        msg = f"zeta must be in [0, 1), got {zeta!r}"
        raise ConfigError(msg)
    omega_d = omega_n * math.sqrt(1 - zeta**2)
    if omega_d >= math.pi / dt:
        msg = (
            f"omega_n = {omega_n} rad/s is above the Nyquist frequency pi/dt = "
            f"{math.pi / dt:.1f} rad/s for dt = {dt} s"
        )
        raise ConfigError(msg)
    T = 2 * math.pi / omega_d
    N = max(1, round(T / dt))
    a = math.exp(-zeta * omega_n * dt)
    return a, N, T


def exponential_filter_taps(
    omega_n: float, zeta: float, dt: float = 0.002
) -> NDArray[np.float64]:
    """FIR taps of the discrete exponential filter, shape (N,), summing to 1.

    Raises
    ------
    ConfigError
        Non-positive omega_n or dt, zeta outside [0, 1), or omega above Nyquist.

    Examples
    --------
    >>> w = exponential_filter_taps(19.149, 0.00514)
    >>> w.size, round(float(w.sum()), 12)
    (164, 1.0)
    """
    a, N, _ = _filter_params(omega_n, zeta, dt)
    w = a ** np.arange(N)
    return np.asarray(w / w.sum(), dtype=np.float64)


def exponential_filter(
    x: npt.ArrayLike,
    omega_n: float,
    zeta: float,
    dt: float = 0.002,
    *,
    method: str = "fir",
    extend: bool = True,
) -> NDArray[np.float64]:
    """Filter signals (time-first) with the exponential filter, each column alone.

    Parameters
    ----------
    x : array-like, shape (n_steps,) or (n_steps, n_axes)
        Uniformly sampled signals, at rest at ``x[0]`` before the first sample.
    omega_n, zeta : float
        First-mode natural frequency [rad/s] and damping ratio.
    dt : float, optional
        Sample period [s].
    method : {"fir", "recursive"}
        Direct convolution with the taps or the equivalent recursion.
    extend : bool, optional
        Append ``N - 1`` samples (input held at its last value) so the filtered signal
        settles (default True).

    Returns
    -------
    ndarray, shape (n_steps [+ N - 1], ...) like x
    """
    arr = check_finite(x, name="signal")
    one_d = arr.ndim == 1
    if one_d:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] < 1:
        msg = f"Expected a signal with shape (n_steps,) or (n_steps, n_axes), got {arr.shape}"
        raise ShapeError(msg)
    a, N, _ = _filter_params(omega_n, zeta, dt)
    if extend:
        arr = np.vstack([arr, np.repeat(arr[-1:], N - 1, axis=0)])
    x0 = arr[0]
    d = arr - x0
    if method == "fir":
        w = a ** np.arange(N)
        w /= w.sum()
        out = np.empty_like(d)
        for j in range(d.shape[1]):
            out[:, j] = np.convolve(d[:, j], w)[: d.shape[0]]
    elif method == "recursive":
        aN = a**N
        b = (1 - a) / (1 - aN) if a < 1 else 1.0 / N
        out = np.empty_like(d)
        y = np.zeros(d.shape[1])
        delayed = (
            np.vstack([np.zeros((N, d.shape[1])), d[:-N]])
            if d.shape[0] > N
            else np.zeros_like(d)
        )
        if a < 1:
            for k in range(d.shape[0]):
                y = a * y + b * (d[k] - aN * delayed[k])
                out[k] = y
        else:  # zeta = 0: plain moving average
            out = np.cumsum(d - delayed, axis=0) * b
    else:
        msg = f"method must be 'fir' or 'recursive', got {method!r}"
        raise ConfigError(msg)
    out = out + x0
    return np.asarray(out[:, 0] if one_d else out, dtype=np.float64)


def tilt_compensation(
    acceleration: npt.ArrayLike, *, yaw: npt.ArrayLike | None = None, g: float = GRAVITY
) -> NDArray[np.float64]:
    """Container orientations that keep the liquid surface flat (eqs. 2.30-2.31).

    Parameters
    ----------
    acceleration : array-like, shape (n_steps, 3)
        Container acceleration in base-aligned axes [m/s^2].
    yaw : array-like, shape (n_steps,), optional
        Commanded yaw gamma [rad]; None gives the thesis form (no yaw).
    g : float, optional

    Returns
    -------
    ndarray, shape (n_steps, 3, 3)
        Rotations whose z-axis is along ``(a_x, a_y, g + a_z)``.

    Raises
    ------
    ShapeError
        Bad shape, NaN, or an acceleration with ``g + a_z <= 0`` (free fall), naming
        the sample.
    """
    acc = check_finite(acceleration, name="acceleration")
    if acc.ndim != 2 or acc.shape[1] != 3:
        msg = f"Expected acceleration with shape (n_steps, 3), got {acc.shape}"
        raise ShapeError(msg)
    gz = g + acc[:, 2]
    if (gz <= 0).any():
        k = int(np.flatnonzero(gz <= 0)[0])
        msg = f"sample {k}: g + a_z = {gz[k]:.3f} m/s^2 <= 0; the liquid would leave the container"
        raise ShapeError(msg)
    horiz = np.hypot(acc[:, 0], acc[:, 1])
    beta = np.arctan(horiz / gz)
    direction = np.arctan2(acc[:, 1], acc[:, 0])
    if yaw is None:
        phi = np.pi + direction
        return rot_z(phi) @ rot_y(-beta) @ rot_z(-phi)
    gam = check_finite(yaw, name="yaw")
    if gam.shape != (acc.shape[0],):
        msg = f"Expected yaw with shape ({acc.shape[0]},), got {gam.shape}"
        raise ShapeError(msg)
    alpha = direction - gam
    return rot_z(gam) @ rot_z(alpha) @ rot_y(beta) @ rot_z(-alpha)


def compensate_orientation(
    motion: Motion,
    *,
    yaw_aware: bool = True,
    tcp2base_start: npt.ArrayLike | None = None,
    g: float = GRAVITY,
) -> Motion:
    """Replace a motion's orientation by the tilt-compensated one.

    The new relative rotation is ``R0^T R_comp R0`` (start TCP frame), with ``R_comp``
    from :func:`tilt_compensation` on the motion's exact linear acceleration, and the
    motion's yaw kept when ``yaw_aware``; ``R0`` is the start TCP rotation (default
    identity: TCP axes aligned with the base, as in the 2024 campaign). The result's
    angular velocity and acceleration are finite differences of the new orientation.
    """
    R0 = (
        np.eye(3)
        if tcp2base_start is None
        else np.asarray(tcp2base_start, dtype=np.float64)[:3, :3]
    )
    R = tilt_compensation(
        motion.linear_acceleration, yaw=motion.yaw[:, 0] if yaw_aware else None, g=g
    )
    R_rel = R0.T @ R @ R0
    quat = quat_from_matrix(R_rel)
    # continuous sign (no flips between samples)
    flip = np.cumsum(np.r_[0, (np.sum(quat[1:] * quat[:-1], axis=1) < 0)]) % 2 == 1
    quat = np.where(flip[:, None], -quat, quat)
    pose = motion.pose.copy()
    pose[:, 3:] = quat
    dt = float(motion.t[1] - motion.t[0])
    # angular velocity from R_dot R^T (world of the relative frame)
    Rd = np.gradient(R_rel, dt, axis=0)
    W = Rd @ np.swapaxes(R_rel, -1, -2)
    omega = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
    alpha = np.gradient(omega, dt, axis=0)
    return replace(
        motion,
        name=motion.name + "_compensated",
        pose=pose,
        angular_velocity=omega,
        angular_acceleration=alpha,
    )


def shape_motion(
    motion: Motion, omega_n: float, zeta: float, *, method: str = "fir"
) -> Motion:
    """Exponential-filter a motion: position, yaw, tilt and their exact derivatives.

    Every series is filtered with the same filter, so the derivatives of the shaped
    motion are the filtered exact derivatives. The motion gets ``N - 1`` samples longer.
    """
    dt = float(motion.t[1] - motion.t[0])

    def f(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return exponential_filter(x, omega_n, zeta, dt, method=method)

    pos = f(motion.pose[:, :3])
    vel, acc = f(motion.linear_velocity), f(motion.linear_acceleration)
    yaw, tilt = f(motion.yaw), f(motion.tilt)
    n = pos.shape[0]
    q = quat_from_yaw_tilt(yaw[:, 0], tilt[:, 0])
    omega = np.zeros((n, 3))
    alpha = np.zeros((n, 3))
    omega[:, 0], alpha[:, 0] = tilt[:, 1], tilt[:, 2]
    omega[:, 2], alpha[:, 2] = yaw[:, 1], yaw[:, 2]
    _, N, _ = _filter_params(omega_n, zeta, dt)
    return replace(
        motion,
        name=motion.name + "_shaped",
        t=np.arange(n) * dt + motion.t[0],
        pose=np.column_stack([pos, q]),
        linear_velocity=vel,
        linear_acceleration=acc,
        angular_velocity=omega,
        angular_acceleration=alpha,
        yaw=yaw,
        tilt=tilt,
        duration=motion.duration + (N - 1) * dt,
    )


def shape_ee_trajectory(
    traj: EETrajectory, omega_n: float, zeta: float, *, method: str = "fir"
) -> EETrajectory:
    """Exponential-filter the position of an EE trajectory read from a file.

    The orientation is filtered through its rotation vector relative to the first
    sample, which is exact for rotations about one fixed axis (all lab families).

    Raises
    ------
    ShapeError
        Non-uniform sampling (naming the row), too few samples or bad quaternions.
    """
    t = check_finite(traj.t, name="time")
    pose = check_finite(traj.pose, name="pose")
    if t.ndim != 1 or pose.shape != (t.size, 7) or t.size < 2:
        msg = f"Expected t (n,) and pose (n, 7) with n >= 2, got {t.shape} and {pose.shape}"
        raise ShapeError(msg)
    check_quaternions(pose[:, 3:], name="quaternion")
    dts = np.diff(t)
    dt = float(np.median(dts))
    # the lab's files print time with ~7 significant digits (steps of 2.0000025 ms occur):
    # 0.1 % of a step is uniform for the filter, a skipped or doubled sample is not
    bad = np.flatnonzero(np.abs(dts - dt) > 1e-3 * max(dt, 1e-12))
    if bad.size:
        k = int(bad[0]) + 1
        msg = (
            f"row {k + 1}: time step {dts[k - 1]:.6g} s differs from the sample period {dt:.6g} s; "
            f"the exponential filter needs uniform sampling"
        )
        raise ShapeError(msg)
    pos = exponential_filter(pose[:, :3], omega_n, zeta, dt, method=method)
    R = matrix_from_quat(
        pose[:, 3:] / np.linalg.norm(pose[:, 3:], axis=1, keepdims=True)
    )
    R_rel = np.swapaxes(R[0], -1, -2) @ R
    rv = unwrapped_rotvecs(R_rel)
    rvf = exponential_filter(rv, omega_n, zeta, dt, method=method)
    Rf = R[0] @ matrices_from_rotvecs(rvf)
    q = quat_from_matrix(Rf)
    q = np.where(q[:, 3:4] < 0, -q, q)
    n = pos.shape[0]
    return EETrajectory(t=t[0] + np.arange(n) * dt, pose=np.column_stack([pos, q]))
