"""Input adapter: from a container motion to the inputs of the sloshing models.

The models need, on a uniform time grid,

* the acceleration of the container reference point O (the centre of the container
  bottom) in world axes, gravity excluded;
* the yaw of the container about the world vertical, with its rate and acceleration;
* the tilt angle of the container axis about a horizontal axis ``n`` through O, with
  its rate and acceleration;
* for the models that take a general orientation (``multimode``, ``P6D``), the
  container's orientation in full: a *twist-free* container frame and its angular
  velocity and acceleration about the frame's two horizontal axes (below).

:func:`motion_from_arrays` takes exact values from a generator; :func:`motion_from_ee`
differentiates sampled poses with a Savitzky-Golay filter (a local least-squares
polynomial, exact for polynomials up to ``polyorder``; the lab's EE files carry 15
digits, so the derivatives are accurate to ~1e-8 m/s^2 at 500 Hz).
:func:`motion_from_ee_csv` reads a lab EE file, which is relative to the start pose, and
puts it in the robot base frame with the forward kinematics of the start joints.

Conventions: the world z axis points up. The yaw is the twist about world z of the
rotation ``R(t) R(0)^T`` (unwrapped). The tilt is ``psi = atan2(a . (n x z), a . z)``
where ``a`` is the container axis, so that ``a = R_n(psi) z`` for a tilt about ``n``.

Twist-free container frame (``ContainerMotion.frame``)
------------------------------------------------------
``Q(t) = [e1, e2, a]``, container-to-world, with ``a`` the container axis and ``e1, e2``
perpendicular to it, chosen so that the frame never spins about ``a``: its angular
velocity is ``W = a x a'``, the part of the container's angular velocity perpendicular
to its axis. The container's own spin about its axis (a yaw of an upright container)
is left out on purpose. The liquid in an axisymmetric container is not dragged round
by that spin when it is inviscid (reference ``sloshing_models.md`` §5: "rotation of an
inviscid liquid about the container's own axis is not excited"), so the modes of the
general-orientation models are written in this frame. This is the liquid-yaw
convention ``none`` of the Schoenflies models L2, NL2, PYX (``thl = 0``), not the
``follow`` of P2 or the viscous ``lag`` of P1, Lk, NLk.

Construction: the swing ``S(a)`` (the smallest rotation taking world z to ``a``)
applied to the model axes ``x_m, y_m, z``, then turned about ``a`` by
``chi = int (a_x a_y' - a_y a_x')/(1 + a_z) dt`` (model axes), which cancels the swing
frame's own spin ``-(z . a x a')/(1 + a_z)`` about ``a``. For an upright motion
``Q = [x_m, y_m, z]``; for a tilt about the fixed axis ``n = y_m`` it is
``R_n(psi) [x_m, y_m, z]`` exactly, so the general models reduce to the one-axis forms.
``frame_rate = (W . e1, W . e2)`` and ``frame_acc = (W' . e1, W' . e2)`` with
``W' = a x a''`` (``W'`` has no component along ``a``; the frame components of ``W'``
are the time derivatives of those of ``W`` because ``W`` is the frame's own angular
velocity).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from numba import njit
from numpy.typing import NDArray

from sloshlab._validation import check_finite, check_transforms
from sloshlab.errors import ConfigError, ShapeError
from sloshlab.robots.comau import get_robot

__all__ = [
    "LAB_Q0_2024",
    "N_INPUTS",
    "ContainerMotion",
    "motion_from_arrays",
    "motion_from_ee",
    "motion_from_ee_csv",
]

_LAB = get_robot("smartsix")
#: Start joints of the lab's 2024 campaign (LE/RD/TRD/Tilt_*) [rad], controller convention
#: (the robot data's ``matrix2024``).
LAB_Q0_2024 = tuple(float(v) for v in _LAB.start_configurations["matrix2024"])
#: The lab's tool offset along the flange z axis [m] (the robot data's ``tool_offset``).
LAB_TOOL_OFFSET = float(_LAB.tool_offset[2])
#: Relative tolerance on the uniformity of the time grid (files carry ~15 digits).
UNIFORM_TOL = 1e-4
#: Number of model-input columns (:meth:`ContainerMotion.model_inputs`).
N_INPUTS = 23
#: Smallest ``1 + a_z`` of the container axis ``a`` for the twist-free frame (the frame
#: is undefined for a container upside down).
_FRAME_MIN = 1e-6


@dataclass(frozen=True, slots=True)
class ContainerMotion:
    """Model inputs on a uniform time grid (SI, time-first).

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Uniform time stamps [s].
    acc : ndarray, shape (n_steps, 3)
        Acceleration of the container bottom centre in world axes [m/s^2].
    yaw, yaw_rate, yaw_acc : ndarray, shape (n_steps,)
        Container yaw about world z [rad, rad/s, rad/s^2].
    tilt, tilt_rate, tilt_acc : ndarray, shape (n_steps,)
        Tilt about ``tilt_axis`` [rad, rad/s, rad/s^2].
    tilt_axis : ndarray, shape (3,)
        Horizontal unit vector of the tilt axis in world axes.
    orientation : ndarray, shape (n_steps, 3, 3) or None
        Container-to-world rotation, when known.
    frame : ndarray, shape (n_steps, 3, 3) or None
        Twist-free container frame ``[e1, e2, a]`` (container-to-world, module
        docstring), when the orientation is known. None: the tilt about
        ``tilt_axis`` defines it (``R_n(psi) [x_m, y_m, z]``).
    frame_rate, frame_acc : ndarray, shape (n_steps, 2) or None
        Angular velocity [rad/s] and acceleration [rad/s^2] of the container about
        ``e1`` and ``e2`` (given with ``frame``).
    """

    t: NDArray[np.float64]
    acc: NDArray[np.float64]
    yaw: NDArray[np.float64]
    yaw_rate: NDArray[np.float64]
    yaw_acc: NDArray[np.float64]
    tilt: NDArray[np.float64]
    tilt_rate: NDArray[np.float64]
    tilt_acc: NDArray[np.float64]
    tilt_axis: NDArray[np.float64]
    orientation: NDArray[np.float64] | None = None
    frame: NDArray[np.float64] | None = None
    frame_rate: NDArray[np.float64] | None = None
    frame_acc: NDArray[np.float64] | None = None

    @property
    def dt(self) -> float:
        """Sample period [s]."""
        return float(self.t[1] - self.t[0])

    @property
    def n_steps(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])

    @property
    def frame_azimuth(self) -> float:
        """World azimuth of the model x axis ``x_m = n x z`` [rad]."""
        n = self.tilt_axis
        return float(np.arctan2(-n[0], n[1]))

    def model_inputs(
        self, out: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Stack the inputs of the model right-hand sides, shape ``(n_steps, 23)``.

        Columns 0-12: ``ax, ay, az`` in the model frame (``y_m`` = tilt axis, ``z``
        up, ``x_m = y_m x z``), yaw, yaw rate, yaw acceleration, tilt, tilt rate, tilt
        acceleration, then ``cos yaw, sin yaw, cos tilt, sin tilt`` (precomputed so the
        right-hand sides need no trigonometry of the inputs). Columns 13-22, in the
        twist-free frame ``[e1, e2, a]``: the acceleration of O (3) [m/s^2], the world
        up direction ``z`` (3), the angular velocity about ``e1, e2`` (2) [rad/s] and
        the angular acceleration (2) [rad/s^2]. ``out`` may be a preallocated array of
        that shape.
        """
        n = self.tilt_axis
        U = np.empty((self.n_steps, N_INPUTS)) if out is None else out
        U[:, 0] = self.acc @ np.array([n[1], -n[0], 0.0])
        U[:, 1] = self.acc @ n
        U[:, 2] = self.acc[:, 2]
        U[:, 3] = self.yaw
        U[:, 4] = self.yaw_rate
        U[:, 5] = self.yaw_acc
        U[:, 6] = self.tilt
        U[:, 7] = self.tilt_rate
        U[:, 8] = self.tilt_acc
        np.cos(self.yaw, out=U[:, 9])
        np.sin(self.yaw, out=U[:, 10])
        np.cos(self.tilt, out=U[:, 11])
        np.sin(self.tilt, out=U[:, 12])
        if self.frame is None or self.frame_rate is None or self.frame_acc is None:
            cp, sp = U[:, 11], U[:, 12]
            U[:, 13] = U[:, 0] * cp - U[:, 2] * sp
            U[:, 14] = U[:, 1]
            U[:, 15] = U[:, 0] * sp + U[:, 2] * cp
            U[:, 16] = -sp
            U[:, 17] = 0.0
            U[:, 18] = cp
            U[:, 19] = 0.0
            U[:, 20] = self.tilt_rate
            U[:, 21] = 0.0
            U[:, 22] = self.tilt_acc
        else:
            U[:, 13:16] = np.einsum("ni,nij->nj", self.acc, self.frame)
            U[:, 16:19] = self.frame[:, 2, :]
            U[:, 19:21] = self.frame_rate
            U[:, 21:23] = self.frame_acc
        return U

    def extended(self, duration: float) -> ContainerMotion:
        """Append rest samples (zero acceleration and rates) up to ``duration`` [s]."""
        n_add = int(round((self.t[0] + duration - self.t[-1]) / self.dt))
        if n_add <= 0:
            return self
        t_add = self.t[-1] + self.dt * np.arange(1, n_add + 1)

        def ext(a: NDArray[np.float64], hold: bool) -> NDArray[np.float64]:
            tail = (
                np.repeat(a[-1:], n_add, axis=0)
                if hold
                else np.zeros((n_add, *a.shape[1:]))
            )
            return np.concatenate([a, tail])

        return ContainerMotion(
            t=np.concatenate([self.t, t_add]),
            acc=ext(self.acc, False),
            yaw=ext(self.yaw, True),
            yaw_rate=ext(self.yaw_rate, False),
            yaw_acc=ext(self.yaw_acc, False),
            tilt=ext(self.tilt, True),
            tilt_rate=ext(self.tilt_rate, False),
            tilt_acc=ext(self.tilt_acc, False),
            tilt_axis=self.tilt_axis,
            orientation=None
            if self.orientation is None
            else ext(self.orientation, True),
            frame=None if self.frame is None else ext(self.frame, True),
            frame_rate=None if self.frame_rate is None else ext(self.frame_rate, False),
            frame_acc=None if self.frame_acc is None else ext(self.frame_acc, False),
        )


def twist_free_frame(
    a: NDArray[np.float64],
    a_rate: NDArray[np.float64],
    a_acc: NDArray[np.float64],
    dt: float,
    tilt_axis: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Twist-free container frame and its angular velocity and acceleration.

    Vectorised over leading dimensions (module docstring for the construction).

    Parameters
    ----------
    a, a_rate, a_acc : ndarray, shape (..., n_steps, 3)
        Container axis (unit) in world axes, its first and second time derivatives
        [1/s, 1/s^2].
    dt : float
        Sample period [s] (for the integral of the swing frame's spin).
    tilt_axis : ndarray, shape (..., 3)
        Horizontal unit vector ``y_m`` of the model frame (``x_m = y_m x z``).

    Returns
    -------
    frame : ndarray, shape (..., n_steps, 3, 3)
        ``[e1, e2, a]`` as columns, world axes.
    frame_rate, frame_acc : ndarray, shape (..., n_steps, 2)
        Angular velocity [rad/s] and acceleration [rad/s^2] about ``e1, e2``.

    Raises
    ------
    ConfigError
        When the container points down (``1 + a_z < 1e-6``): the frame is undefined.
    """
    a = np.ascontiguousarray(a, dtype=np.float64)
    lead = a.shape[:-2]
    n = a.shape[-2]
    ym = np.broadcast_to(np.asarray(tilt_axis, dtype=np.float64), (*lead, 3))
    flat = (int(np.prod(lead, dtype=np.int64)), n, 3)
    frame = np.empty((*flat, 3))
    frame_rate = np.empty((*flat[:2], 2))
    frame_acc = np.empty((*flat[:2], 2))
    bad = _twist_free_kernel(
        a.reshape(flat),
        np.ascontiguousarray(a_rate, dtype=np.float64).reshape(flat),
        np.ascontiguousarray(a_acc, dtype=np.float64).reshape(flat),
        float(dt),
        np.ascontiguousarray(ym).reshape(flat[0], 3),
        frame,
        frame_rate,
        frame_acc,
    )
    if bad >= 0:
        k = bad % n
        msg = (
            f"the container axis points down at sample {k} "
            f"(a_z = {a.reshape(-1, 3)[bad, 2]:.6f}); "
            "the twist-free container frame is undefined there"
        )
        raise ConfigError(msg)
    return (
        frame.reshape(*lead, n, 3, 3),
        frame_rate.reshape(*lead, n, 2),
        frame_acc.reshape(*lead, n, 2),
    )


@njit(cache=True, error_model="numpy")
def _twist_free_kernel(
    a: np.ndarray,
    ad: np.ndarray,
    add: np.ndarray,
    dt: float,
    ym: np.ndarray,
    frame: np.ndarray,
    rate: np.ndarray,
    acc: np.ndarray,
) -> int:
    """Compiled body of :func:`twist_free_frame` on ``(B, n, 3)`` arrays.

    Returns the flat index ``b * n + k`` of the first sample where the container
    points down, -1 where none.
    """
    n = a.shape[1]
    for b in range(a.shape[0]):
        y0 = ym[b, 0]
        y1 = ym[b, 1]
        y2 = ym[b, 2]
        # x_m = y_m x z
        x0 = y1
        x1 = -y0
        x2 = 0.0
        chi = 0.0
        prev = 0.0
        for k in range(n):
            a0 = a[b, k, 0]
            a1 = a[b, k, 1]
            a2 = a[b, k, 2]
            den = 1.0 + a2
            if den < _FRAME_MIN:
                return int(b * n + k)
            ax = a0 * x0 + a1 * x1 + a2 * x2
            ay = a0 * y0 + a1 * y1 + a2 * y2
            dax = ad[b, k, 0] * x0 + ad[b, k, 1] * x1 + ad[b, k, 2] * x2
            day = ad[b, k, 0] * y0 + ad[b, k, 1] * y1 + ad[b, k, 2] * y2
            q = 1.0 / den
            r = (ax * day - ay * dax) * q
            if k > 0:
                chi += 0.5 * dt * (r + prev)
            prev = r
            # swing frame columns (model coordinates -> world)
            c11 = 1.0 - q * ax * ax
            c12 = -q * ax * ay
            c22 = 1.0 - q * ay * ay
            sx0 = c11 * x0 + c12 * y0
            sx1 = c11 * x1 + c12 * y1
            sx2 = c11 * x2 + c12 * y2 - ax
            sy0 = c12 * x0 + c22 * y0
            sy1 = c12 * x1 + c22 * y1
            sy2 = c12 * x2 + c22 * y2 - ay
            c = np.cos(chi)
            s = np.sin(chi)
            e10 = c * sx0 + s * sy0
            e11 = c * sx1 + s * sy1
            e12 = c * sx2 + s * sy2
            e20 = c * sy0 - s * sx0
            e21 = c * sy1 - s * sx1
            e22 = c * sy2 - s * sx2
            frame[b, k, 0, 0] = e10
            frame[b, k, 1, 0] = e11
            frame[b, k, 2, 0] = e12
            frame[b, k, 0, 1] = e20
            frame[b, k, 1, 1] = e21
            frame[b, k, 2, 1] = e22
            frame[b, k, 0, 2] = a0
            frame[b, k, 1, 2] = a1
            frame[b, k, 2, 2] = a2
            # W = a x a', W' = a x a''
            for src, dst in ((ad, rate), (add, acc)):
                v0 = src[b, k, 0]
                v1 = src[b, k, 1]
                v2 = src[b, k, 2]
                w0 = a1 * v2 - a2 * v1
                w1 = a2 * v0 - a0 * v2
                w2 = a0 * v1 - a1 * v0
                dst[b, k, 0] = w0 * e10 + w1 * e11 + w2 * e12
                dst[b, k, 1] = w0 * e20 + w1 * e21 + w2 * e22
    return -1


def _check_time(t: npt.ArrayLike) -> NDArray[np.float64]:
    arr = check_finite(t, name="time vector")
    if arr.ndim != 1 or arr.shape[0] < 4:
        msg = f"Expected time vector with shape (n_steps,), n_steps >= 4, got shape {arr.shape}"
        raise ShapeError(msg)
    dt = np.diff(arr)
    if (dt <= 0).any():
        k = int(np.argmax(dt <= 0))
        msg = f"time vector must increase strictly; sample {k + 1} (t = {arr[k + 1]}) does not"
        raise ShapeError(msg)
    dev = np.abs(dt - dt.mean()) / dt.mean()
    if dev.max() > UNIFORM_TOL:
        k = int(np.argmax(dev))
        msg = (
            f"time vector must be uniform (fixed-step RK4 runs on the trajectory sampling); "
            f"step {k} is {dt[k]} s against a mean of {dt.mean()} s. Resample first."
        )
        raise ShapeError(msg)
    return arr


def _vec(x: npt.ArrayLike | None, n: int, name: str) -> NDArray[np.float64]:
    if x is None:
        return np.zeros(n)
    arr = check_finite(x, name=name)
    if arr.shape != (n,):
        msg = f"Expected {name} with shape ({n},), got shape {arr.shape}"
        raise ShapeError(msg)
    return arr


def _axis(tilt_axis: npt.ArrayLike | None) -> NDArray[np.float64]:
    if tilt_axis is None:
        return np.array([0.0, 1.0, 0.0])
    n = check_finite(tilt_axis, name="tilt_axis")
    if n.shape != (3,):
        msg = f"Expected tilt_axis with shape (3,), got shape {n.shape}"
        raise ShapeError(msg)
    n = n.copy()
    n[2] = 0.0
    norm = float(np.linalg.norm(n))
    if norm < 1e-9:
        msg = f"tilt_axis must have a horizontal component, got {tilt_axis!r}"
        raise ConfigError(msg)
    return n / norm


def motion_from_arrays(
    t: npt.ArrayLike,
    acc: npt.ArrayLike,
    *,
    yaw: npt.ArrayLike | None = None,
    yaw_rate: npt.ArrayLike | None = None,
    yaw_acc: npt.ArrayLike | None = None,
    tilt: npt.ArrayLike | None = None,
    tilt_rate: npt.ArrayLike | None = None,
    tilt_acc: npt.ArrayLike | None = None,
    tilt_axis: npt.ArrayLike | None = None,
) -> ContainerMotion:
    """Build model inputs from exact values (e.g. an analytic trajectory generator).

    Parameters
    ----------
    t : array-like, shape (n_steps,)
        Uniform time stamps [s].
    acc : array-like, shape (n_steps, 3)
        Acceleration of the container bottom centre, world axes [m/s^2].
    yaw, yaw_rate, yaw_acc : array-like, shape (n_steps,), optional
        Container yaw [rad], rate [rad/s], acceleration [rad/s^2]; zero if omitted.
    tilt, tilt_rate, tilt_acc : array-like, shape (n_steps,), optional
        Tilt about ``tilt_axis`` [rad, rad/s, rad/s^2]; zero if omitted.
    tilt_axis : array-like, shape (3,), optional
        Horizontal tilt axis in world axes (default world y).

    Returns
    -------
    ContainerMotion

    Raises
    ------
    ShapeError
        Wrong shapes, NaN, or a non-uniform time grid.
    """
    tt = _check_time(t)
    n = tt.shape[0]
    a = check_finite(acc, name="acceleration")
    if a.shape != (n, 3):
        msg = f"Expected acceleration with shape ({n}, 3), got shape {a.shape}"
        raise ShapeError(msg)
    return ContainerMotion(
        t=tt,
        acc=a,
        yaw=_vec(yaw, n, "yaw"),
        yaw_rate=_vec(yaw_rate, n, "yaw_rate"),
        yaw_acc=_vec(yaw_acc, n, "yaw_acc"),
        tilt=_vec(tilt, n, "tilt"),
        tilt_rate=_vec(tilt_rate, n, "tilt_rate"),
        tilt_acc=_vec(tilt_acc, n, "tilt_acc"),
        tilt_axis=_axis(tilt_axis),
    )


def _derivatives(
    x: NDArray[np.float64], dt: float, window: int, polyorder: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    from scipy.signal import savgol_filter

    n = x.shape[0]
    win = min(window, n if n % 2 else n - 1)
    if win <= polyorder:
        msg = f"too few samples ({n}) for a smooth derivative of order {polyorder}"
        raise ShapeError(msg)
    d1 = savgol_filter(x, win, polyorder, deriv=1, delta=dt, axis=0, mode="interp")
    d2 = savgol_filter(x, win, polyorder, deriv=2, delta=dt, axis=0, mode="interp")
    return d1, d2


def motion_from_ee(
    t: npt.ArrayLike,
    tcp2world: npt.ArrayLike,
    *,
    bottom_offset: float = 0.0,
    tilt_axis: npt.ArrayLike | None = None,
    window: int = 9,
    polyorder: int = 4,
) -> ContainerMotion:
    """Build model inputs from sampled TCP poses in the world frame.

    Parameters
    ----------
    t : array-like, shape (n_steps,)
        Uniform time stamps [s].
    tcp2world : array-like, shape (n_steps, 4, 4)
        TCP poses in a world frame with z up. The TCP z axis is the container axis.
    bottom_offset : float, optional
        Position of the container bottom centre along the TCP z axis [m] (0: the TCP
        is the bottom centre, as for the lab's 0.08 m tool).
    tilt_axis : array-like, shape (3,), optional
        Horizontal tilt axis in world axes. By default it is estimated from the sample
        of largest tilt (world y if the container never tilts by more than 1e-6 rad).
    window, polyorder : int, optional
        Savitzky-Golay window (samples, odd) and polynomial order of the smooth
        differentiation.

    Returns
    -------
    ContainerMotion

    Raises
    ------
    ShapeError
        Wrong shapes, NaN, improper rotations, or a non-uniform time grid.
    ConfigError
        A container pointing down (its twist-free frame is undefined).
    """
    tt = _check_time(t)
    T = check_transforms(tcp2world, name="tcp2world")
    n = tt.shape[0]
    if T.shape != (n, 4, 4):
        msg = f"Expected tcp2world with shape ({n}, 4, 4), got shape {T.shape}"
        raise ShapeError(msg)
    dt = float((tt[-1] - tt[0]) / (n - 1))
    R = T[:, :3, :3]
    p = T[:, :3, 3] + float(bottom_offset) * R[:, :, 2]
    _, acc = _derivatives(p, dt, window, polyorder)
    # yaw: twist about world z of R(t) R(0)^T
    rel = R @ R[0].T
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(rel).as_quat()  # x, y, z, w
    yaw = np.unwrap(2.0 * np.arctan2(q[:, 2], q[:, 3]))
    yaw_rate, yaw_acc = _derivatives(yaw, dt, window, polyorder)
    # tilt of the container axis
    a = R[:, :, 2]
    z = np.array([0.0, 0.0, 1.0])
    if tilt_axis is None:
        cross = np.cross(z, a)
        s = np.linalg.norm(cross, axis=1)
        k = int(np.argmax(s))
        axis = cross[k] / s[k] if s[k] > 1e-6 else np.array([0.0, 1.0, 0.0])
    else:
        axis = _axis(tilt_axis)
    axis = _axis(axis)
    x_m = np.cross(axis, z)
    tilt = np.unwrap(np.arctan2(a @ x_m, a @ z))
    tilt_rate, tilt_acc = _derivatives(tilt, dt, window, polyorder)
    a_rate, a_acc = _derivatives(a, dt, window, polyorder)
    frame, frame_rate, frame_acc = twist_free_frame(a, a_rate, a_acc, dt, axis)
    return ContainerMotion(
        t=tt,
        acc=acc,
        yaw=yaw,
        yaw_rate=yaw_rate,
        yaw_acc=yaw_acc,
        tilt=tilt,
        tilt_rate=tilt_rate,
        tilt_acc=tilt_acc,
        tilt_axis=axis,
        orientation=R.copy(),
        frame=frame,
        frame_rate=frame_rate,
        frame_acc=frame_acc,
    )


def motion_from_ee_csv(
    path: str | Path,
    *,
    robot: str = "smartsix",
    q0: npt.ArrayLike = LAB_Q0_2024,
    tool_offset: float = LAB_TOOL_OFFSET,
    start_pose: npt.ArrayLike | None = None,
    bottom_offset: float = 0.0,
    tilt_axis: npt.ArrayLike | None = None,
) -> ContainerMotion:
    """Read a lab EE CSV (relative to the start pose) and build the model inputs.

    The file holds ``t, x, y, z, qx, qy, qz, qw`` relative to the start TCP pose:
    translation in base axes, rotation post-multiplied in the start TCP frame. The
    start pose is the forward kinematics of ``q0`` with a tool of ``tool_offset``
    along the flange z axis (or ``start_pose`` if given). The robot base frame is
    the world frame (z up).

    Parameters
    ----------
    path : str or Path
        EE CSV file.
    robot : str, optional
        Robot name for :func:`sloshlab.robots.get_robot`.
    q0 : array-like, shape (6,), optional
        Start joints [rad] (default: the 2024 campaign's).
    tool_offset : float, optional
        TCP offset along the flange z axis [m].
    start_pose : array-like, shape (4, 4), optional
        Start TCP pose in the base frame; overrides ``robot``/``q0``.
    bottom_offset, tilt_axis
        As in :func:`motion_from_ee`.

    Returns
    -------
    ContainerMotion
    """
    from sloshlab.trajectory.io import absolute_tcp_poses, read_ee_csv

    traj = read_ee_csv(path)
    if start_pose is None:
        from sloshlab._validation import check_joints
        from sloshlab.robots import Tool, get_robot

        model = get_robot(robot)
        tool = Tool.from_offset((0.0, 0.0, float(tool_offset)))
        start = model.fk(check_joints(q0, name="q0")) @ tool.flange2tcp
    else:
        start = check_transforms(start_pose, name="start_pose")
    tcp2world = absolute_tcp_poses(traj.transforms(), start)
    return motion_from_ee(
        traj.t, tcp2world, bottom_offset=bottom_offset, tilt_axis=tilt_axis
    )
