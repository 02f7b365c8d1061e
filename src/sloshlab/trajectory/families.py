"""The test-motion families (thesis Chapter 4, MATRIX 2024) and the EE generator (§3.2.2).

Every generator returns a :class:`Motion`: time, the EE pose relative to the start pose
in the lab's convention (translation in base-aligned axes, rotation in the start TCP
frame; see :func:`sloshlab.trajectory.io.absolute_tcp_poses`) and the exact analytic
linear and angular velocity and acceleration, plus the yaw and tilt angle series the
sloshing models take.

Thesis families (F. Vittuari's files, reproduced to 2e-13 m; ``idle`` = 1.002 s):

* :func:`rotdec` — rotation of ``theta`` about a vertical axis at distance ``d``:
  ``x = d sin th, y = d cos th - d``, yaw ``th = theta * s(u)``, s the rounded
  trapezoid, T = 3 s;
* :func:`translrotdec` — the same plus ``t_y * quintic(u)`` along y, T = 2.5 s;
* :func:`lemniscate` — a lemniscate of Bernoulli (half-length 0.5 m along y) through
  the start point, path parameter a cosine-blend trapezoid, yaw 900 deg with the quintic;
* :func:`tilting` — ``t_y * quintic(u)`` along y and a tilt ``0 -> psi -> 0`` about the
  TCP x-axis, the rounded trapezoid over each half.

MATRIX 2024 families (reproduce the lab files to 4e-15 m; ``idle`` = 1 s):
:func:`matrix_le`, :func:`matrix_rd`, :func:`matrix_trd` and their ``Tilt_`` forms;
:func:`matrix_motion` builds one from its lab name, e.g. ``"RD_2D_0.3m_6.3s_720deg"``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.frames import quat_about_axis, quat_multiply
from sloshlab.trajectory.fir import _times
from sloshlab.trajectory.io import EETrajectory, write_ee_csv
from sloshlab.trajectory.profiles import evaluate_law
from sloshlab.trajectory.sampling import n_samples, sample_law

__all__ = [
    "MATRIX_NAME_PATTERN",
    "Motion",
    "ee_trajectory",
    "lemniscate",
    "matrix_le",
    "matrix_motion",
    "matrix_rd",
    "matrix_trd",
    "rotdec",
    "thesis_family_motions",
    "tilting",
    "translrotdec",
]

DEFAULT_DT = 0.002
#: Idle prefix of the thesis-era files [s] (502 rows at 500 Hz).
THESIS_IDLE = 1.002
#: Idle prefix of the 2024/2025 files [s] (501 rows at 500 Hz).
MATRIX_IDLE = 1.0

MATRIX_NAME_PATTERN = re.compile(
    r"^(?P<tilt>Tilt_)?(?P<family>LE|RD|TRD)_(?P<dim>2D|3D)_(?P<dist>[0-9.]+)m_"
    r"(?P<duration>[0-9.]+)s_(?P<angle>[0-9.]+)deg$"
)


@dataclass(frozen=True, slots=True)
class Motion:
    """An end-effector test motion with exact derivatives.

    Not a second :class:`~sloshlab.trajectory.io.EETrajectory`: that one is the pose
    samples a file holds (``t``, ``pose``); a ``Motion`` is a *generated* motion, the
    same samples plus what only the generator knows (the exact analytic velocities and
    accelerations, the yaw and tilt series the sloshing models take, the start
    configuration, the idle prefix, the parameters). :meth:`to_ee_trajectory` keeps the
    samples and drops the rest.

    Attributes
    ----------
    name : str
        Lab-style name.
    t : ndarray, shape (n_steps,)
        Time [s], ``k * dt``, including the idle prefix.
    pose : ndarray, shape (n_steps, 7)
        ``(x, y, z, qx, qy, qz, qw)`` relative to the start pose [m, -].
    linear_velocity, linear_acceleration : ndarray, shape (n_steps, 3)
        [m/s], [m/s^2] in base-aligned axes.
    angular_velocity, angular_acceleration : ndarray, shape (n_steps, 3)
        [rad/s], [rad/s^2] in the start TCP frame.
    yaw : ndarray, shape (n_steps, 3)
        Rotation about the vertical (start TCP z) axis: angle, rate, acceleration
        [rad, rad/s, rad/s^2].
    tilt : ndarray, shape (n_steps, 3)
        Rotation about the start TCP x-axis: angle, rate, acceleration.
    start_configuration : str or None
        Key of :attr:`sloshlab.robots.RobotModel.start_configurations` the motion is
        meant to start from (Smart SiX).
    idle : float
        Rest time before the motion [s].
    duration : float
        Duration of the motion itself [s].
    """

    name: str
    t: NDArray[np.float64]
    pose: NDArray[np.float64]
    linear_velocity: NDArray[np.float64]
    linear_acceleration: NDArray[np.float64]
    angular_velocity: NDArray[np.float64]
    angular_acceleration: NDArray[np.float64]
    yaw: NDArray[np.float64]
    tilt: NDArray[np.float64]
    start_configuration: str | None = None
    idle: float = 0.0
    duration: float = 0.0
    parameters: dict[str, float | str] = field(default_factory=dict)

    def to_ee_trajectory(self) -> EETrajectory:
        """Return the :class:`~sloshlab.trajectory.io.EETrajectory` (t, pose)."""
        return EETrajectory(t=self.t.copy(), pose=self.pose.copy())

    def write_csv(self, path: str | Path, *, layout: str = "thesis") -> Path:
        """Write ``t, x, y, z, qx, qy, qz, qw`` (default: the lab's ``;`` layout)."""
        return write_ee_csv(path, self.t, self.pose, layout=layout)

    def peaks(self) -> dict[str, float]:
        """Peak norms: linear velocity [m/s], acceleration [m/s^2], angular ones."""
        return {
            "linear_velocity": float(
                np.linalg.norm(self.linear_velocity, axis=1).max()
            ),
            "linear_acceleration": float(
                np.linalg.norm(self.linear_acceleration, axis=1).max()
            ),
            "angular_velocity": float(
                np.linalg.norm(self.angular_velocity, axis=1).max()
            ),
            "angular_acceleration": float(
                np.linalg.norm(self.angular_acceleration, axis=1).max()
            ),
        }

    def with_idle(self, idle: float, dt: float = DEFAULT_DT) -> Motion:
        """Return the motion with a different idle prefix (a whole number of dt)."""
        n_old = round(self.idle / dt)
        n_new = n_samples(idle, dt, name="idle") if idle > 0 else 0

        def pad(a: NDArray[np.float64]) -> NDArray[np.float64]:
            core = a[n_old:]
            return np.concatenate([np.repeat(core[:1], n_new, axis=0), core])

        n = self.t.size - n_old + n_new
        return replace(
            self,
            t=_times(n, dt),
            pose=pad(self.pose),
            linear_velocity=pad(self.linear_velocity),
            linear_acceleration=pad(self.linear_acceleration),
            angular_velocity=pad(self.angular_velocity),
            angular_acceleration=pad(self.angular_acceleration),
            yaw=pad(self.yaw),
            tilt=pad(self.tilt),
            idle=float(idle),
        )


# ----------------------------------------------------------------------------- helpers


def _grid(
    duration: float, idle: float, dt: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Time stamps k*dt and normalised time u in [0, 1] of the motion part."""
    n_mot = n_samples(duration, dt)
    n_idle = n_samples(idle, dt, name="idle") if idle > 0 else 0
    if idle < 0:
        msg = f"idle must be >= 0 s, got {idle}"
        raise ConfigError(msg)
    k = np.arange(n_idle + n_mot + 1)
    u = np.clip((k - n_idle) / n_mot, 0.0, 1.0)
    return _times(k.size, dt), u


def _law(
    name: str, u: NDArray[np.float64], duration: float, scale: float = 1.0, **kw: float
) -> NDArray[np.float64]:
    """Angle-like series scale * s(u) with time derivatives, shape (3, n)."""
    v = evaluate_law(name, u, **kw)
    return np.stack([scale * v[0], scale * v[1] / duration, scale * v[2] / duration**2])


def _circle(
    a: float, th: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the circle x = a sin th, y = a cos th - a with time derivatives; each shape (3, n)."""
    q, qd, qdd = th
    s, c = np.sin(q), np.cos(q)
    x = np.stack([a * s, a * c * qd, a * (c * qdd - s * qd**2)])
    y = np.stack([a * c - a, -a * s * qd, -a * (s * qdd + c * qd**2)])
    return x, y


_AXES = np.eye(3)


def _rot_quat(axis: int, angle: NDArray[np.float64]) -> NDArray[np.float64]:
    return quat_about_axis(_AXES[axis], np.ravel(angle))


def _build(
    name: str,
    t: NDArray[np.float64],
    pos: NDArray[np.float64],
    yaw: NDArray[np.float64] | None,
    tilt: NDArray[np.float64] | None,
    *,
    start: str | None,
    idle: float,
    duration: float,
    canonical: bool = True,
    parameters: dict[str, float | str] | None = None,
) -> Motion:
    """Assemble a Motion from (3, 3, n) position derivatives and angle series (3, n)."""
    n = t.size
    zero = np.zeros((3, n))
    yaw = zero if yaw is None else yaw
    tilt = zero if tilt is None else tilt
    if np.any(yaw[0] != 0) and np.any(tilt[0] != 0):
        q = quat_multiply(_rot_quat(2, yaw[0]), _rot_quat(0, tilt[0]))
    elif np.any(tilt[0] != 0):
        q = _rot_quat(0, tilt[0])
    else:
        q = _rot_quat(2, yaw[0])
    if canonical:
        q = np.where(q[:, 3:4] < 0, -q, q)
    p = pos[:, 0, :].T - pos[:, 0, 0][None, :]
    omega = np.zeros((n, 3))
    alpha = np.zeros((n, 3))
    omega[:, 0], alpha[:, 0] = tilt[1], tilt[2]
    omega[:, 2], alpha[:, 2] = yaw[1], yaw[2]
    return Motion(
        name=name,
        t=t,
        pose=np.column_stack([p, q]),
        linear_velocity=pos[:, 1, :].T.copy(),
        linear_acceleration=pos[:, 2, :].T.copy(),
        angular_velocity=omega,
        angular_acceleration=alpha,
        yaw=yaw.T.copy(),
        tilt=tilt.T.copy(),
        start_configuration=start,
        idle=float(idle),
        duration=float(duration),
        parameters=dict(parameters or {}),
    )


def _check_param(
    value: float, name: str, *, positive: bool = False, nonneg: bool = False
) -> float:
    if not (
        isinstance(value, int | float | np.floating | np.integer)
        and math.isfinite(value)
    ):
        msg = f"{name} must be a finite number, got {value!r}"
        raise ConfigError(msg)
    if positive and value <= 0:
        msg = f"{name} must be > 0, got {value}"
        raise ConfigError(msg)
    if nonneg and value < 0:
        msg = f"{name} must be >= 0, got {value}"
        raise ConfigError(msg)
    return float(value)


# ----------------------------------------------------------------------------- thesis


def rotdec(
    theta: float,
    d: float,
    *,
    duration: float = 3.0,
    dt: float = DEFAULT_DT,
    idle: float = THESIS_IDLE,
) -> Motion:
    """RotDec: rotation ``theta`` [rad] about a vertical axis at distance ``d`` [m].

    Examples
    --------
    >>> m = rotdec(2.5 * np.pi, 0.2)
    >>> m.pose[-1, :2].round(9).tolist(), m.start_configuration
    ([0.2, -0.2], 'rotdec')
    """
    _check_param(theta, "theta")
    _check_param(d, "d", nonneg=True)
    _check_param(duration, "duration", positive=True)
    t, u = _grid(duration, idle, dt)
    th = _law("rounded_trapezoid", u, duration, theta)
    x, y = _circle(d, th)
    pos = np.stack([x, y, np.zeros_like(x)])
    return _build(
        f"RotDec_d{d:g}m_theta{math.degrees(theta):g}deg_{duration:g}s",
        t,
        pos,
        th,
        None,
        start="rotdec",
        idle=idle,
        duration=duration,
        parameters={"theta": theta, "d": d, "duration": duration},
    )


def translrotdec(
    theta: float,
    d: float,
    *,
    ty: float = 1.0,
    duration: float = 2.5,
    dt: float = DEFAULT_DT,
    idle: float = THESIS_IDLE,
) -> Motion:
    """TranslRotDec: RotDec plus a translation ``ty`` [m] along y with the quintic law."""
    _check_param(theta, "theta")
    _check_param(d, "d", nonneg=True)
    _check_param(ty, "ty")
    _check_param(duration, "duration", positive=True)
    t, u = _grid(duration, idle, dt)
    th = _law("rounded_trapezoid", u, duration, theta)
    x, y = _circle(d, th)
    y = y + _law("quintic", u, duration, ty)
    pos = np.stack([x, y, np.zeros_like(x)])
    return _build(
        f"TranslRotDec_d{d:g}m_theta{math.degrees(theta):g}deg_ty{ty:g}m_{duration:g}s",
        t,
        pos,
        th,
        None,
        start="translrotdec",
        idle=idle,
        duration=duration,
        parameters={"theta": theta, "d": d, "ty": ty, "duration": duration},
    )


def _quotient(N: NDArray[np.float64], D: NDArray[np.float64]) -> NDArray[np.float64]:
    """(F, F', F'') of F = N / D from (value, first, second) derivative stacks."""
    f = N[0] / D[0]
    f1 = (N[1] * D[0] - N[0] * D[1]) / D[0] ** 2
    f2 = (N[2] - 2 * f1 * D[1] - f * D[2]) / D[0]
    return np.stack([f, f1, f2])


def _chain(F: NDArray[np.float64], ph: NDArray[np.float64]) -> NDArray[np.float64]:
    """Time derivatives of F(phi(t)) from dF/dphi stacks and phi's time stack."""
    return np.stack([F[0], F[1] * ph[1], F[2] * ph[1] ** 2 + F[1] * ph[2]])


def lemniscate(
    duration: float,
    *,
    size: float = 0.5,
    yaw: float = 5 * np.pi,
    dt: float = DEFAULT_DT,
    idle: float = THESIS_IDLE,
) -> Motion:
    """Lemniscate: a figure-eight of Bernoulli with half-length ``size`` along y.

    ``y = a cos p / (1 + sin^2 p)``, ``x = a sin p cos p / (1 + sin^2 p)`` with
    ``p = -pi/2 + 2 pi L(u)`` (L the cosine-blend trapezoid, 10 % ramps), through the
    start point; the yaw goes 0 -> ``yaw`` [rad] with the quintic law.
    """
    _check_param(duration, "duration", positive=True)
    a = _check_param(size, "size", positive=True)
    _check_param(yaw, "yaw")
    t, u = _grid(duration, idle, dt)
    ph = _law("cosine_trapezoid", u, duration, 2 * np.pi)
    ph[0] -= np.pi / 2
    s, c = np.sin(ph[0]), np.cos(ph[0])
    D = np.stack([1 + s * s, 2 * s * c, 2 * (c * c - s * s)])
    Ny = np.stack([a * c, -a * s, -a * c])
    s2, c2 = np.sin(2 * ph[0]), np.cos(2 * ph[0])
    Nx = np.stack([a / 2 * s2, a * c2, -2 * a * s2])
    y = _chain(_quotient(Ny, D), ph)
    x = _chain(_quotient(Nx, D), ph)
    ps = _law("quintic", u, duration, yaw)
    pos = np.stack([x, y, np.zeros_like(x)])
    return _build(
        f"Lemniscate_{a:g}m_{duration:g}s",
        t,
        pos,
        ps,
        None,
        start="lemniscate",
        idle=idle,
        duration=duration,
        parameters={"size": a, "yaw": yaw, "duration": duration},
    )


def tilting(
    duration: float,
    psi: float,
    *,
    ty: float = 1.0,
    dt: float = DEFAULT_DT,
    idle: float = THESIS_IDLE,
) -> Motion:
    """Tilting: ``ty`` [m] along y (quintic) and a tilt 0 -> ``psi`` -> 0 [rad] about TCP x."""
    _check_param(duration, "duration", positive=True)
    _check_param(psi, "psi")
    _check_param(ty, "ty")
    t, u = _grid(duration, idle, dt)
    y = _law("quintic", u, duration, ty)
    first = u <= 0.5
    uh = np.where(first, 2 * u, 2 - 2 * u)
    v = evaluate_law("rounded_trapezoid", uh)
    half = duration / 2
    sign = np.where(first, 1.0, -1.0)
    ti = np.stack([psi * v[0], sign * psi * v[1] / half, psi * v[2] / half**2])
    z = np.zeros_like(y)
    pos = np.stack([z, y, z])
    return _build(
        f"Tilting_{duration:g}s_psi{math.degrees(psi):g}deg_ty{ty:g}m",
        t,
        pos,
        None,
        ti,
        start="tilting",
        idle=idle,
        duration=duration,
        parameters={"psi": psi, "ty": ty, "duration": duration},
    )


# ----------------------------------------------------------------------------- MATRIX 2024


def _dim(dim: str) -> bool:
    if dim not in ("2D", "3D"):
        msg = f"dim must be '2D' or '3D', got {dim!r}"
        raise ConfigError(msg)
    return dim == "3D"


def _matrix_name(
    tilt: float | None, fam: str, dim: str, dist: float, duration: float, angle: float
) -> str:
    deg = math.degrees(tilt) if tilt is not None else math.degrees(angle)
    return f"{'Tilt_' if tilt is not None else ''}{fam}_{dim}_{dist:g}m_{duration:g}s_{deg:g}deg"


def matrix_le(
    duration: float,
    *,
    dim: str = "2D",
    yaw: float = 5 * np.pi,
    tilt_amplitude: float | None = None,
    dt: float = DEFAULT_DT,
    idle: float = MATRIX_IDLE,
) -> Motion:
    """MATRIX LE: lemniscate of Gerono (a = 0.5 m), yaw ``yaw`` or a tilt ``A sin 2p``.

    ``x = (a/2) sin(2p + pi)``, ``y = a cos(p + pi/2)``, ``p = 2 pi s(u)``; 3D adds
    ``z = y^2 - x^2``. With ``tilt_amplitude`` A (Tilt_LE) there is no yaw and the tilt
    about the TCP x-axis is ``A sin(2p)``.
    """
    is3d = _dim(dim)
    _check_param(duration, "duration", positive=True)
    a, b = 0.5, 1.0
    t, u = _grid(duration, idle, dt)
    p = _law("rounded_trapezoid", u, duration, 2 * np.pi)
    q, qd, qdd = p
    s2, c2 = np.sin(2 * q + np.pi), np.cos(2 * q + np.pi)
    x = np.stack([a / 2 * s2, a * qd * c2, a * qdd * c2 - 2 * a * qd**2 * s2])
    s1, c1 = np.sin(q + np.pi / 2), np.cos(q + np.pi / 2)
    y = np.stack([a * c1, -a * qd * s1, -a * qdd * s1 - a * qd**2 * c1])
    if is3d:
        z = np.stack(
            [
                (y[0] ** 2 - x[0] ** 2) / b**2,
                (2 * y[0] * y[1] - 2 * x[0] * x[1]) / b**2,
                (2 * y[1] ** 2 + 2 * y[0] * y[2] - 2 * x[1] ** 2 - 2 * x[0] * x[2])
                / b**2,
            ]
        )
    else:
        z = np.zeros_like(x)
    pos = np.stack([x, y, z])
    if tilt_amplitude is None:
        ya = _law("rounded_trapezoid", u, duration, yaw)
        ti = None
    else:
        A = _check_param(tilt_amplitude, "tilt_amplitude")
        ya = None
        ti = np.stack(
            [
                A * np.sin(2 * q),
                2 * A * qd * np.cos(2 * q),
                2 * A * qdd * np.cos(2 * q) - 4 * A * qd**2 * np.sin(2 * q),
            ]
        )
    return _build(
        _matrix_name(tilt_amplitude, "LE", dim, 0.0, duration, yaw),
        t,
        pos,
        ya,
        ti,
        start="matrix2024",
        idle=idle,
        duration=duration,
        parameters={"family": "LE", "dim": dim, "duration": duration},
    )


def matrix_rd(
    duration: float,
    *,
    dim: str = "2D",
    radius: float = 0.3,
    angle: float = 4 * np.pi,
    tilt_amplitude: float | None = None,
    dt: float = DEFAULT_DT,
    idle: float = MATRIX_IDLE,
) -> Motion:
    """MATRIX RD: ``angle`` about a vertical axis at ``radius``; 3D adds a saddle in z.

    ``x = a sin th``, ``y = a cos th - a``, ``th = angle s(u)``; 3D:
    ``z = -(x^2 - (y + a)^2)/b^2 - a^2/b^2`` with b = 1.5 m. Tilt_RD: no yaw, tilt
    ``A sin th``.
    """
    is3d = _dim(dim)
    _check_param(duration, "duration", positive=True)
    a = _check_param(radius, "radius", nonneg=True)
    b = 1.5
    t, u = _grid(duration, idle, dt)
    th = _law("rounded_trapezoid", u, duration, angle)
    x, y = _circle(a, th)
    if is3d:
        w = y[0] + a
        z = np.stack(
            [
                -(x[0] ** 2 - w**2) / b**2 - a**2 / b**2,
                -(2 * x[0] * x[1] - 2 * w * y[1]) / b**2,
                -(2 * x[1] ** 2 + 2 * x[0] * x[2] - 2 * y[1] ** 2 - 2 * w * y[2])
                / b**2,
            ]
        )
    else:
        z = np.zeros_like(x)
    pos = np.stack([x, y, z])
    if tilt_amplitude is None:
        ya, ti = th, None
    else:
        A = _check_param(tilt_amplitude, "tilt_amplitude")
        q, qd, qdd = th
        ya = None
        ti = np.stack(
            [
                A * np.sin(q),
                A * qd * np.cos(q),
                A * qdd * np.cos(q) - A * qd**2 * np.sin(q),
            ]
        )
    return _build(
        _matrix_name(tilt_amplitude, "RD", dim, a, duration, angle),
        t,
        pos,
        ya,
        ti,
        start="matrix2024",
        idle=idle,
        duration=duration,
        parameters={"family": "RD", "dim": dim, "radius": a, "duration": duration},
    )


def matrix_trd(
    duration: float,
    *,
    dim: str = "2D",
    radius: float = 0.3,
    angle: float = 1.5 * np.pi,
    translation: float = 1.0,
    tilt_amplitude: float | None = None,
    dt: float = DEFAULT_DT,
    idle: float = MATRIX_IDLE,
) -> Motion:
    """MATRIX TRD: RD plus ``translation * s(u)`` along y; 3D adds ``(a/2) sin(4 th / 3)``.

    Tilt_TRD: no yaw, tilt ``A sin(4 th / 3)``.
    """
    is3d = _dim(dim)
    _check_param(duration, "duration", positive=True)
    a = _check_param(radius, "radius", nonneg=True)
    bt = _check_param(translation, "translation")
    t, u = _grid(duration, idle, dt)
    th = _law("rounded_trapezoid", u, duration, angle)
    x, y = _circle(a, th)
    y = y + _law("rounded_trapezoid", u, duration, bt)
    q, qd, qdd = th
    k = 4.0 / 3.0
    if is3d:
        z = np.stack(
            [
                a / 2 * np.sin(k * q),
                a / 2 * k * qd * np.cos(k * q),
                a / 2 * k * (qdd * np.cos(k * q) - k * qd**2 * np.sin(k * q)),
            ]
        )
    else:
        z = np.zeros_like(x)
    pos = np.stack([x, y, z])
    if tilt_amplitude is None:
        ya, ti = th, None
    else:
        A = _check_param(tilt_amplitude, "tilt_amplitude")
        ya = None
        ti = np.stack(
            [
                A * np.sin(k * q),
                A * k * qd * np.cos(k * q),
                A * k * (qdd * np.cos(k * q) - k * qd**2 * np.sin(k * q)),
            ]
        )
    return _build(
        _matrix_name(tilt_amplitude, "TRD", dim, a, duration, angle),
        t,
        pos,
        ya,
        ti,
        start="matrix2024",
        idle=idle,
        duration=duration,
        parameters={"family": "TRD", "dim": dim, "radius": a, "duration": duration},
    )


def matrix_motion(
    name: str, *, dt: float = DEFAULT_DT, idle: float = MATRIX_IDLE
) -> Motion:
    """Build a MATRIX 2024 motion from its lab name.

    Parameters
    ----------
    name : str
        ``<family>_<2D|3D>_<a>m_<Te>s_<angle>deg`` with family LE, RD, TRD, Tilt_LE,
        Tilt_RD or Tilt_TRD; the angle is the total yaw, or for ``Tilt_*`` the tilt
        amplitude. A trailing ``.csv`` is ignored.

    Returns
    -------
    Motion
        With the lab's 1 s idle prefix by default; ``start_configuration`` is
        ``"matrix2024"``.

    Raises
    ------
    ConfigError
        A name that does not follow the pattern, naming the part that is wrong.

    Examples
    --------
    >>> m = matrix_motion("RD_2D_0.3m_6.3s_720deg")
    >>> m.t.size, round(m.duration, 3)
    (3651, 6.3)
    """
    base = Path(name).name
    if base.endswith(".csv"):
        base = base[:-4]
    m = MATRIX_NAME_PATTERN.match(base)
    if m is None:
        msg = (
            f"motion name {name!r} does not match <family>_<2D|3D>_<a>m_<Te>s_<angle>deg "
            f"with family LE, RD, TRD, Tilt_LE, Tilt_RD or Tilt_TRD, "
            f"e.g. 'RD_2D_0.3m_6.3s_720deg' or 'Tilt_TRD_3D_0.3m_2.5s_30deg'"
        )
        raise ConfigError(msg)
    fam, dim = m["family"], m["dim"]
    try:
        dist, duration, angle = (
            float(m["dist"]),
            float(m["duration"]),
            math.radians(float(m["angle"])),
        )
    except ValueError as err:
        msg = f"motion name {name!r}: a number in it cannot be read ({err})"
        raise ConfigError(msg) from err
    tilt = angle if m["tilt"] else None
    if fam == "LE":
        mo = matrix_le(
            duration,
            dim=dim,
            yaw=5 * np.pi if tilt is not None else angle,
            tilt_amplitude=tilt,
            dt=dt,
            idle=idle,
        )
    elif fam == "RD":
        mo = matrix_rd(
            duration,
            dim=dim,
            radius=dist,
            angle=4 * np.pi if tilt is not None else angle,
            tilt_amplitude=tilt,
            dt=dt,
            idle=idle,
        )
    else:
        mo = matrix_trd(
            duration,
            dim=dim,
            radius=dist,
            angle=1.5 * np.pi if tilt is not None else angle,
            tilt_amplitude=tilt,
            dt=dt,
            idle=idle,
        )
    return replace(mo, name=base)


# ----------------------------------------------------------------------------- thesis set


def thesis_family_motions(*, dt: float = DEFAULT_DT) -> dict[str, Motion]:
    """Return the 14 thesis test motions (§4.2), keyed by the lab's file basename.

    Each :class:`Motion` has ``start_configuration`` set to ``"rotdec"``,
    ``"translrotdec"``, ``"lemniscate"`` or ``"tilting"`` (Smart SiX, thesis eqs.
    4.2-4.5) and reproduces the lab file of the same name to 2e-13 m (1.002 s idle; the
    6 s lemniscate has none, as its file).
    """
    out: dict[str, Motion] = {}
    for d, th, tag in [
        (0.2, 2.5 * np.pi, "7.854"),
        (0.3, 2 * np.pi, "6.2832"),
        (0.3, 2.5 * np.pi, "7.854"),
    ]:
        key = f"distanza_asse_{d:g}[m]_angolo_{tag}[rad]"
        out[key] = replace(rotdec(th, d, dt=dt), name=key)
    for d, th, tag in [
        (0.2, 1.5 * np.pi, "4.7124"),
        (0.2, 2 * np.pi, "6.2832"),
        (0.3, np.pi, "3.1416"),
        (0.3, 1.5 * np.pi, "4.7124"),
    ]:
        key = f"TRASL_ROT_DEC_distanza_asse_{d:g}[m]_angolo_{tag}[rad]"
        out[key] = replace(translrotdec(th, d, dt=dt), name=key)
    for T in (4, 5):
        key = f"Lemniscata_fuoco_0.5[m]_tempo_{T}[s]_angolo_15.708[rad]"
        out[key] = replace(lemniscate(float(T), dt=dt), name=key)
    out["lemniscata_zero_6s"] = replace(
        lemniscate(6.0, dt=dt, idle=0.0), name="lemniscata_zero_6s"
    )
    for Tt, psi, tag in [
        (1.3, np.pi / 6, "0.5236"),
        (1.4, np.pi / 6, "0.5236"),
        (1.5, np.pi / 6, "0.5236"),
        (1.5, np.pi / 4, "0.7854"),
    ]:
        key = f"TILTING_tempo_{Tt:g}[s]_angolo_{tag}[rad]"
        out[key] = replace(tilting(Tt, psi, dt=dt), name=key)
    return out


# ----------------------------------------------------------------------------- §3.2.2


def ee_trajectory(
    duration: float,
    *,
    law: str = "trapezoidal",
    translation: npt.ArrayLike = (0.0, 0.0, 0.0),
    rot_x: float = 0.0,
    rot_z: float = 0.0,
    radius: float = 0.0,
    order: int = 5,
    dt: float = DEFAULT_DT,
    idle: float = 0.0,
    name: str = "ee_trajectory",
) -> Motion:
    """Return the thesis' end-effector trajectory generator (§3.2.2, eqs. 3.8-3.10).

    Parameters
    ----------
    duration : float
        Duration T [s].
    law : str, optional
        ``"trapezoidal"`` (FIR T/2, T/4, T/4), ``"spline"`` (``order`` FIR filters of
        T/order) or an analytic law (``"rounded_trapezoid"``, ``"quintic"``,
        ``"cosine_trapezoid"``).
    translation : array-like, shape (3,), optional
        ``[x, y, z]`` displacement [m] (base-aligned axes).
    rot_x, rot_z : float, optional
        Rotation [rad] about the TCP x or z axis; at most one may be non-zero.
    radius : float, optional
        Distance r [m] from the TCP to the centre of a ``rot_z`` rotation:
        ``t_r = [r cos(Rz s) - r, r sin(Rz s), 0]``.
    dt, idle : float, optional
        Sample period and rest prefix [s].

    Returns
    -------
    Motion

    Raises
    ------
    ConfigError
        Both rotations given, a bad duration, law or parameter.
    """
    tr = np.asarray(translation, dtype=np.float64)
    if tr.shape != (3,) or not np.isfinite(tr).all():
        msg = f"translation must be 3 finite numbers [x, y, z] in m, got {np.asarray(translation).tolist()}"
        raise ConfigError(msg)
    _check_param(rot_x, "rot_x")
    _check_param(rot_z, "rot_z")
    r = _check_param(radius, "radius", nonneg=True)
    if rot_x != 0 and rot_z != 0:
        msg = (
            "give one rotation only: rot_x and rot_z are both non-zero (thesis §3.2.2)"
        )
        raise ConfigError(msg)
    if r != 0 and rot_z == 0:
        msg = "radius is the distance to the centre of a rot_z rotation; give rot_z too"
        raise ConfigError(msg)
    _check_param(duration, "duration", positive=True)
    t_m, S = sample_law(law, duration, dt=dt, order=order)
    n_idle = n_samples(idle, dt, name="idle") if idle > 0 else 0
    S = np.concatenate([np.zeros((3, n_idle)), S], axis=1)
    t = _times(S.shape[1], dt)
    pos = tr[:, None, None] * S[None, :, :]
    ang_z = rot_z * S
    if rot_z != 0 and r != 0:
        q, qd, qdd = ang_z
        c, s = np.cos(q), np.sin(q)
        pos[0] += np.stack([r * c - r, -r * s * qd, -r * (s * qdd + c * qd**2)])
        pos[1] += np.stack([r * s, r * c * qd, r * (c * qdd - s * qd**2)])
    yaw = ang_z if rot_z != 0 else None
    tilt = rot_x * S if rot_x != 0 else None
    return _build(
        name,
        t,
        pos,
        yaw,
        tilt,
        start=None,
        idle=float(n_idle * dt),
        duration=float(t_m[-1]),
        parameters={"law": law, "duration": duration},
    )
