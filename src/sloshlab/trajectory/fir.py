"""FIR (moving-average) trajectory generation (thesis §2.3, §3.2.2; Biagiotti–Melchiorri).

A reference signal ``r(k)`` (a step for a rest-to-rest move, a staircase of via-points
for a multi-segment move) passes through a cascade of ``n`` moving-average filters of
``N_i = T_i / dt`` taps. The output is of class C^(n-1); its derivatives are computed
by one buffer difference per stage (thesis eqs. 2.37-2.42):

``q_i^(j)(k) = (q_(i-1)^(j-1)(k) - q_(i-1)^(j-1)(k - N_i)) / (N_i dt)``

so stage ``i`` knows the derivatives of its output up to order ``i``. These are the
exact backward differences ``q^(j)(k) = nabla^j q(k) / dt^j`` of the sampled trajectory.

Two sampling modes (both implementations, stated once):

* ``mode="exact"`` (default): the samples of the *continuous* cascade (thesis eq. 2.36)
  for a piecewise-constant reference, ``r(t) = r_k`` on ``[k dt, (k+1) dt)``. With
  ``N_i = T_i / dt`` taps, the n-th derivative is piecewise constant on the sample
  intervals; the buffer differences give it and an exact polynomial (Taylor) step
  integrates it to the lower orders, so every derivative of order < n is the exact
  continuous value at ``t = k dt`` (the thesis' "compute the n-th derivative with the
  filters, then integrate", §2.3.3, with exact instead of rectangular integration).
  The n-th derivative reported at sample k is its value on ``((k-1) dt, k dt]``.
  A rest-to-rest move lasts exactly ``sum(N_i) dt`` (Biagiotti's design duration):
  ``q(0) = q0``, ``q(K) = q0 + h`` and orders 1..n-1 vanish at both ends.
* ``mode="discrete"``: the discrete FIR of eq. 2.40 (moving averages of the samples,
  as a controller running the filters computes them), the reference entering one sample
  late so that ``q(0) = r(0)``; its derivatives are the backward differences
  ``nabla^j q / dt^j``. It settles ``n - 1`` samples before ``sum(N_i) dt``.

In both modes, peak ``|q^(1)| = |h| / (N_1 dt)``, and when ``T_j >= T_(j+1) + ... + T_n``
every bound ``q_max^(i) = q_max^(i-1) / T_i`` is attained (time-optimal, as ruckig's).

Two implementations agree to 1e-12: :func:`fir_filter` (batch, vectorised, for
planning) and :class:`FirStreamer` (circular buffers, one sample per call, for online
use).

:class:`FirTrajectory` is a *motion law*, not a joint trajectory: any number of axes in
any unit (a normalised ``s`` in [0, 1], a position in m, an angle in rad), with every
derivative up to the cascade's order ``n`` and the :class:`FirDesign` that made it.
Joint moves are built from such a law (:func:`sloshlab.trajectory.joint_move`, eqs.
3.11-3.12) and are the one joint type,
:class:`~sloshlab.joint_trajectory.JointTrajectory`; a FIR cascade run directly on the
six joints becomes one with :meth:`FirTrajectory.to_joint_trajectory`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._validation import check_finite
from sloshlab.errors import ConfigError, ShapeError
from sloshlab.joint_trajectory import N_JOINTS, JointTrajectory

__all__ = [
    "FirDesign",
    "FirStreamer",
    "FirTrajectory",
    "design_fir",
    "fir_filter",
    "fir_time_constants",
    "fir_trajectory",
    "fir_via_points",
    "n_taps_from_durations",
    "spline_time_constants",
    "trapezoidal_time_constants",
]

#: Relative slack when turning T_i / dt into an integer number of taps.
_TAP_EPS = 1e-9


def trapezoidal_time_constants(duration: float) -> tuple[float, float, float]:
    """Time constants of the thesis' trapezoidal-acceleration law: T/2, T/4, T/4 [s].

    >>> trapezoidal_time_constants(2.0)
    (1.0, 0.5, 0.5)
    """
    _check_positive(duration, "duration")
    return duration / 2, duration / 4, duration / 4


def spline_time_constants(duration: float, order: int) -> tuple[float, ...]:
    """Time constants of the thesis' spline law of order n: n filters of T/n [s].

    >>> spline_time_constants(3.0, 3)
    (1.0, 1.0, 1.0)
    """
    _check_positive(duration, "duration")
    if not (isinstance(order, int | np.integer) and order >= 1):
        msg = f"spline order must be an integer >= 1, got {order!r}"
        raise ConfigError(msg)
    return (duration / order,) * int(order)


def _times(n: int, dt: float) -> NDArray[np.float64]:
    """Time stamps ``k * dt`` [s], k = 0..n-1."""
    return np.asarray(np.arange(n) * float(dt), dtype=np.float64)


def _check_positive(x: float, name: str) -> None:
    if not (
        isinstance(x, int | float | np.floating | np.integer)
        and math.isfinite(x)
        and x > 0
    ):
        msg = f"{name} must be a positive finite number, got {x!r}"
        raise ConfigError(msg)


def n_taps_from_durations(
    durations: Sequence[float] | npt.ArrayLike, dt: float
) -> NDArray[np.int64]:
    """Return the number of taps ``N_i = ceil(T_i / dt)`` (exact multiples are kept).

    Raises
    ------
    ConfigError
        A duration that is not positive and finite, or a bad ``dt``.
    """
    _check_positive(dt, "dt")
    T = np.atleast_1d(np.asarray(durations, dtype=np.float64))
    if T.ndim != 1 or T.size == 0:
        msg = f"Expected a non-empty list of filter durations, got shape {T.shape}"
        raise ConfigError(msg)
    for i, Ti in enumerate(T):
        if not (math.isfinite(Ti) and Ti > 0):
            msg = f"filter duration T[{i}] = {Ti!r} s; must be positive and finite"
            raise ConfigError(msg)
    return np.maximum(np.ceil(T / dt * (1 - _TAP_EPS)), 1).astype(np.int64)


# --------------------------------------------------------------------------- design


def _check_constraints(T: list[float]) -> list[float]:
    """Biagiotti's CheckConstraintsT: enforce T_i >= T_(i+1) + T_(i+2)."""
    n = len(T)
    for _ in range(100000):
        if n >= 2 and T[n - 2] < T[n - 1]:
            g = math.sqrt(T[n - 2] * T[n - 1])
            T[n - 2] = T[n - 1] = g
        changed = False
        for i in range(n - 3, -1, -1):
            if T[i] < T[i + 1] + T[i + 2]:
                r = T[i + 2] / (2 * T[i + 1])
                a = -r + math.sqrt(r * r + T[i] / T[i + 1])
                a = min(max(a, 0.95), 0.999999)
                T[i] /= a
                T[i + 1] *= a
                changed = True
                break
        if not changed:
            return T
    msg = "time-constant design did not converge"  # pragma: no cover
    raise ConfigError(msg)  # pragma: no cover


def _merge_constraints(T: list[float], T_w: list[float]) -> list[float]:
    """Biagiotti's MergeConstraintsT: place frequency time constants 2 pi / w."""
    out: list[float] = []
    j = 0
    for Ti in T:
        if j < len(T_w) and T_w[j] >= Ti:
            out.append(T_w[j])
            j += 1
        else:
            out.append(Ti)
    return out + T_w[j:]


def fir_time_constants(
    limits: Sequence[float] | npt.ArrayLike,
    frequencies: Sequence[float] | npt.ArrayLike = (),
) -> tuple[float, ...]:
    """Time constants from kinematic limits and frequencies to suppress (continuous).

    The Biagiotti–Melchiorri procedure (``BuildTrajectoryGenerator``): start from
    ``T_k = |K_k / K_(k+1)|``, enforce ``T_i >= T_(i+1) + T_(i+2)`` (CheckConstraints),
    then merge ``2 pi / omega`` for each frequency (MergeConstraints).

    Parameters
    ----------
    limits : array-like, shape (m,)
        ``[h_max, v_max, a_max, j_max, ...]`` (displacement, then bounds on the
        derivatives), in consistent units (e.g. m, m/s, m/s^2, ...).
    frequencies : array-like, optional
        Angular frequencies to suppress [rad/s].

    Returns
    -------
    tuple of float
        The time constants [s], ``m - 1 + len(frequencies)`` of them.

    Raises
    ------
    ConfigError
        Fewer than two limits, a zero or non-finite limit, or a bad frequency.

    Examples
    --------
    >>> [round(x, 4) for x in fir_time_constants([1, 10, 3, 0.4, 0.4, 4])]
    [2.4502, 1.6002, 0.8501, 0.7501, 0.1]
    """
    K = np.asarray(limits, dtype=np.float64).ravel()
    if K.size < 2:
        msg = f"limits must hold [h_max, v_max, ...] (at least 2 values), got {K.tolist()}"
        raise ConfigError(msg)
    for i, k in enumerate(K):
        if not (math.isfinite(k) and k != 0):
            names = ["h_max", "v_max", "a_max", "j_max", "snap_max"]
            nm = names[i] if i < len(names) else f"limit[{i}]"
            msg = f"{nm} = {k!r}; every limit must be finite and non-zero"
            raise ConfigError(msg)
    W = np.asarray(frequencies, dtype=np.float64).ravel()
    for i, w in enumerate(W):
        if not (math.isfinite(w) and w > 0):
            msg = f"frequency[{i}] = {w!r} rad/s; must be positive and finite"
            raise ConfigError(msg)
    T = [float(abs(K[i] / K[i + 1])) for i in range(K.size - 1)]
    T = _check_constraints(T)
    T_w = sorted((2 * math.pi / float(w) for w in W), reverse=True)
    return tuple(_merge_constraints(T, T_w))


@dataclass(frozen=True, slots=True)
class FirDesign:
    """A discrete FIR cascade.

    Attributes
    ----------
    time_constants : tuple of float
        Continuous design values T_i [s].
    n_taps : ndarray of int, shape (n,)
        Taps per filter, ``ceil(T_i / dt)``.
    dt : float
        Sample period [s].
    """

    time_constants: tuple[float, ...]
    n_taps: NDArray[np.int64]
    dt: float

    @property
    def duration(self) -> float:
        """Discrete design duration ``sum(N_i) * dt`` [s]."""
        return float(self.n_taps.sum()) * self.dt

    @property
    def order(self) -> int:
        """Number of filters n (the trajectory is C^(n-1))."""
        return int(self.n_taps.size)


def design_fir(
    limits: Sequence[float] | npt.ArrayLike,
    frequencies: Sequence[float] | npt.ArrayLike = (),
    *,
    dt: float = 0.002,
) -> FirDesign:
    """Design a FIR cascade from limits and frequencies (see :func:`fir_time_constants`).

    Raises
    ------
    ConfigError
        As :func:`fir_time_constants`, or a frequency above the Nyquist frequency
        ``pi / dt``.

    Examples
    --------
    >>> s = 1.2
    >>> round(design_fir([0.5, 5 / s, 10 / s**2, 60 / s**3, 200 / s**4], [18.9612]).duration, 6)
    1.364
    """
    _check_positive(dt, "dt")
    for i, w in enumerate(np.asarray(frequencies, dtype=np.float64).ravel()):
        if w >= math.pi / dt:
            msg = (
                f"frequency[{i}] = {w} rad/s is at or above the Nyquist frequency "
                f"pi/dt = {math.pi / dt:.1f} rad/s for dt = {dt} s"
            )
            raise ConfigError(msg)
    T = fir_time_constants(limits, frequencies)
    return FirDesign(
        time_constants=T, n_taps=n_taps_from_durations(T, dt), dt=float(dt)
    )


# --------------------------------------------------------------------------- batch


@dataclass(frozen=True, slots=True)
class FirTrajectory:
    """A FIR-generated motion law with all its derivatives (any axes, any unit).

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Time [s], ``k * dt``.
    derivatives : ndarray, shape (n + 1, n_steps, n_axes)
        ``derivatives[j]`` is the j-th time derivative (j = 0: position), in the units
        of the input per s^j.
    design : FirDesign
    """

    t: NDArray[np.float64]
    derivatives: NDArray[np.float64]
    design: FirDesign

    @property
    def q(self) -> NDArray[np.float64]:
        """Position, shape (n_steps, n_axes)."""
        return np.asarray(self.derivatives[0], dtype=np.float64)

    @property
    def qd(self) -> NDArray[np.float64]:
        """Velocity, shape (n_steps, n_axes)."""
        return np.asarray(self.derivatives[1], dtype=np.float64)

    @property
    def qdd(self) -> NDArray[np.float64]:
        """Acceleration, shape (n_steps, n_axes) (zeros for a 1-filter cascade)."""
        if self.derivatives.shape[0] < 3:
            return np.zeros_like(self.derivatives[0])
        return np.asarray(self.derivatives[2], dtype=np.float64)

    @property
    def duration(self) -> float:
        """Time span [s]."""
        return float(self.t[-1] - self.t[0])

    def peaks(self) -> NDArray[np.float64]:
        """Peak |q^(j)| per order and axis, shape (n + 1, n_axes)."""
        return np.asarray(np.abs(self.derivatives).max(axis=1), dtype=np.float64)

    def to_joint_trajectory(self) -> JointTrajectory:
        """Return the law as a joint trajectory, when its six axes are the joints [rad].

        ``q``, ``qd`` and ``qdd`` (zeros for a 1-filter cascade) become the
        trajectory's; higher derivatives are dropped.

        Raises
        ------
        ShapeError
            The law does not have 6 axes.
        """
        if self.derivatives.shape[2] != N_JOINTS:
            msg = (
                f"a FIR law of {self.derivatives.shape[2]} axes is not a joint "
                f"trajectory; expected {N_JOINTS} axes (the joints)"
            )
            raise ShapeError(msg)
        return JointTrajectory(t=self.t, q=self.q, qd=self.qd, qdd=self.qdd)


def _moving_average(
    x: NDArray[np.float64], n: int, x_before: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Mean of x[k-n+1 .. k] (x = x_before before sample 0) as a running sum.

    ``y(k) = y(k-1) + (x(k) - x(k-n)) / n`` with ``y(-1) = x_before``, accumulated in
    sample order exactly as :class:`FirStreamer` does.
    """
    d = (x - _shift(x, n, x_before)) / n
    return np.cumsum(np.concatenate([x_before[None, :], d]), axis=0)[1:]


def _shift(
    x: NDArray[np.float64], n: int, before: NDArray[np.float64]
) -> NDArray[np.float64]:
    out = np.empty_like(x)
    out[:n] = before
    out[n:] = x[: x.shape[0] - n]
    return out


def fir_filter(
    reference: npt.ArrayLike,
    durations: Sequence[float] | npt.ArrayLike,
    *,
    dt: float = 0.002,
    mode: str = "exact",
) -> NDArray[np.float64]:
    """Pass a sampled reference through the FIR cascade (batch implementation).

    Parameters
    ----------
    reference : array-like, shape (n_steps,) or (n_steps, n_axes)
        Reference set-points (piecewise constant: steps / via-points); the system is at
        rest at ``reference[0]`` before sample 0.
    durations : array-like, shape (n,)
        Filter durations T_i [s] (taps ``ceil(T_i / dt)``).
    dt : float, optional
        Sample period [s].
    mode : {"exact", "discrete"}, optional
        See the module docstring.

    Returns
    -------
    ndarray, shape (n + 1, n_steps, n_axes)
        Position and its first n derivatives.

    Raises
    ------
    ShapeError, ConfigError
        Bad shapes, NaN, or bad durations.
    """
    r = check_finite(reference, name="reference")
    if r.ndim == 1:
        r = r[:, None]
    if r.ndim != 2 or r.shape[0] < 1:
        msg = f"Expected reference with shape (n_steps,) or (n_steps, n_axes), got {r.shape}"
        raise ShapeError(msg)
    N = n_taps_from_durations(durations, dt)
    r0 = r[0].copy()
    return _run_mode(_shift(r, 1, r0), r0, N, float(dt), mode)


def _cascade(
    x0: NDArray[np.float64], r0: NDArray[np.float64], N: NDArray[np.int64], dt: float
) -> NDArray[np.float64]:
    """Run the cascade on the stage-0 signal x0 (at rest at r0 before sample 0)."""
    zero = np.zeros_like(r0)
    prev = [x0]
    for i, n in enumerate(N):
        n = int(n)
        cur = [_moving_average(prev[0], n, r0)]
        for j in range(1, i + 2):
            x = prev[j - 1]
            before = r0 if j == 1 else zero
            cur.append((x - _shift(x, n, before)) / (n * dt))
        prev = cur
    return np.stack(prev)


def _taylor_increment(
    prev: list[NDArray[np.float64]], c: NDArray[np.float64], j: int, n: int, dt: float
) -> NDArray[np.float64]:
    """Exact change of order j over one interval with constant n-th derivative c.

    ``prev[m]`` is order m at the interval start (m = 0..n-1). Shared by the batch and
    the streaming code so both do the same floating-point operations.
    """
    inc = c * (dt ** (n - j) / math.factorial(n - j))
    for m in range(n - 1 - j, 0, -1):
        inc = inc + prev[j + m] * (dt**m / math.factorial(m))
    return inc


def _exact_from_top(
    c: NDArray[np.float64], x_init: NDArray[np.float64], dt: float, n: int
) -> NDArray[np.float64]:
    """Integrate a piecewise-constant n-th derivative exactly (batch).

    ``c[k]`` (k >= 1) is the n-th derivative on ``((k-1) dt, k dt]``; ``c[0]`` is
    ignored. Returns orders 0..n at the samples, shape (n + 1, n_steps, n_axes).
    """
    n_steps = c.shape[0]
    out = np.zeros((n + 1,) + c.shape)
    out[n] = c
    out[n, 0] = 0.0
    for j in range(n - 1, -1, -1):
        prev = [out[m][:-1] for m in range(n)]
        inc = _taylor_increment(prev, c[1:], j, n, dt)
        start = x_init if j == 0 else np.zeros_like(x_init)
        out[j] = np.cumsum(np.concatenate([start[None, :], inc]), axis=0)[:n_steps]
    return out


def _run_mode(
    x0: NDArray[np.float64],
    r0: NDArray[np.float64],
    N: NDArray[np.int64],
    dt: float,
    mode: str,
) -> NDArray[np.float64]:
    if mode == "discrete":
        return _cascade(x0, r0, N, dt)
    if mode == "exact":
        n = int(N.size)
        top = _cascade(x0, r0, N, dt)[n]
        return _exact_from_top(top, r0, dt, n)
    msg = f"mode must be 'exact' or 'discrete', got {mode!r}"
    raise ConfigError(msg)


def fir_trajectory(
    displacement: float | npt.ArrayLike,
    durations: Sequence[float] | npt.ArrayLike,
    *,
    dt: float = 0.002,
    start: float | npt.ArrayLike = 0.0,
    mode: str = "exact",
) -> FirTrajectory:
    """Rest-to-rest FIR trajectory of one or several synchronised axes (batch).

    Parameters
    ----------
    displacement : float or array-like, shape (n_axes,)
        Step size h per axis.
    durations : array-like, shape (n,)
        Filter durations T_i [s], e.g. :func:`trapezoidal_time_constants` or
        :attr:`FirDesign.time_constants`.
    dt : float, optional
        Sample period [s] (default 0.002 s, 500 Hz).
    start : float or array-like, shape (n_axes,), optional
        Start position.
    mode : {"exact", "discrete"}, optional
        Exact samples of the continuous cascade (default) or the discrete FIR.

    Returns
    -------
    FirTrajectory
        ``sum(N_i) + 1`` samples from ``start`` to ``start + displacement``.

    Examples
    --------
    >>> tr = fir_trajectory(1.0, trapezoidal_time_constants(1.0), dt=0.01)
    >>> float(tr.q[0, 0]), round(float(tr.q[-1, 0]), 12), round(tr.duration, 12)
    (0.0, 1.0, 1.0)
    >>> round(float(tr.peaks()[1, 0]), 9)  # h / T1
    2.0
    """
    h = np.atleast_1d(check_finite(displacement, name="displacement"))
    q0 = np.broadcast_to(
        np.atleast_1d(check_finite(start, name="start")), h.shape
    ).astype(np.float64)
    if h.ndim != 1:
        msg = f"Expected displacement with shape (n_axes,), got {h.shape}"
        raise ShapeError(msg)
    N = n_taps_from_durations(durations, dt)
    K = int(N.sum())
    unit = _unit_profile(N, float(dt), K + 1, mode)
    der = unit[:, :, None] * h[None, None, :]
    der[0] += q0
    design = FirDesign(
        tuple(float(x) for x in np.atleast_1d(np.asarray(durations, float))),
        N,
        float(dt),
    )
    return FirTrajectory(t=_times(K + 1, dt), derivatives=der, design=design)


def _unit_profile(
    N: NDArray[np.int64], dt: float, n_steps: int, mode: str = "exact"
) -> NDArray[np.float64]:
    """Unit-step response and derivatives, shape (n + 1, n_steps), one axis."""
    x0 = np.ones((n_steps, 1))
    x0[0] = 0.0  # the step enters the cascade at sample 1 (one-sample entry delay)
    return _run_mode(x0, np.zeros(1), N, dt, mode)[:, :, 0]


def fir_via_points(
    points: npt.ArrayLike,
    durations: Sequence[float] | npt.ArrayLike,
    *,
    segment_time: float | npt.ArrayLike,
    dt: float = 0.002,
    mode: str = "exact",
) -> FirTrajectory:
    """Multi-segment trajectory through via-points by superposition of steps.

    The reference is a staircase that jumps to ``points[i]`` at ``i * segment_time``
    (or at the given times); the cascade smooths each step and the responses add.
    Derivative bounds hold when the steps are at least ``sum(T_i)`` apart, or when
    the net displacement entering any window of length T_1 stays below h_max.

    Parameters
    ----------
    points : array-like, shape (n_points,) or (n_points, n_axes)
        Via-points; the first is the start (at rest).
    durations : array-like, shape (n,)
        Filter durations T_i [s].
    segment_time : float or array-like, shape (n_points - 1,)
        Time between successive steps [s] (scalar) or the step times of points[1:].
    dt : float, optional

    Returns
    -------
    FirTrajectory
        From the first step until the last one has settled.
    """
    P = check_finite(points, name="via-points")
    if P.ndim == 1:
        P = P[:, None]
    if P.ndim != 2 or P.shape[0] < 2:
        msg = f"Expected at least 2 via-points with shape (n_points, n_axes), got {P.shape}"
        raise ShapeError(msg)
    N = n_taps_from_durations(durations, dt)
    st = np.asarray(segment_time, dtype=np.float64)
    if st.ndim == 0:
        _check_positive(float(st), "segment_time")
        times = np.arange(1, P.shape[0]) * float(st) - float(st)
    else:
        times = check_finite(st, name="segment_time")
        if (
            times.shape != (P.shape[0] - 1,)
            or (np.diff(times) < 0).any()
            or times[0] < 0
        ):
            msg = f"step times must be {P.shape[0] - 1} non-decreasing values >= 0, got {times.tolist()}"
            raise ConfigError(msg)
    idx = np.round(times / dt).astype(np.int64)
    K = int(idx[-1] + N.sum())
    x0 = np.repeat(P[:1], K + 1, axis=0)
    for i, k in enumerate(idx):
        x0[k + 1 :] = P[i + 1]  # a step commanded at sample k enters at k + 1
    der = _run_mode(x0, P[0].copy(), N, float(dt), mode)
    design = FirDesign(
        tuple(float(x) for x in np.atleast_1d(np.asarray(durations, float))),
        N,
        float(dt),
    )
    return FirTrajectory(t=_times(K + 1, dt), derivatives=der, design=design)


# --------------------------------------------------------------------------- streaming


class FirStreamer:
    """Online FIR cascade with circular buffers: one sample per :meth:`step`.

    Parameters
    ----------
    durations : array-like, shape (n,)
        Filter durations T_i [s].
    dt : float, optional
        Sample period [s].
    initial : float or array-like, shape (n_axes,), optional
        Rest position before the first sample.
    mode : {"exact", "discrete"}, optional
        As :func:`fir_filter`.

    Notes
    -----
    Stage ``i`` keeps a buffer of the last ``N_i`` values of its input (position and
    derivatives); its output position is the running buffer mean (newest in, oldest
    out), and its output derivative of
    order j is ``(newest - oldest) / (N_i dt)`` of the input's order j - 1 (thesis
    eq. 3.5). The reference enters one sample late, as in :func:`fir_filter`, with
    which it agrees to 1e-12.

    Examples
    --------
    >>> fs = FirStreamer([0.02, 0.01], dt=0.01, initial=0.0)
    >>> [round(float(fs.step(1.0)[0, 0]), 3) for _ in range(5)]
    [0.0, 0.25, 0.75, 1.0, 1.0]
    """

    def __init__(
        self,
        durations: Sequence[float] | npt.ArrayLike,
        *,
        dt: float = 0.002,
        initial: float | npt.ArrayLike = 0.0,
        mode: str = "exact",
    ) -> None:
        if mode not in ("exact", "discrete"):
            msg = f"mode must be 'exact' or 'discrete', got {mode!r}"
            raise ConfigError(msg)
        self.mode = mode
        self.n_taps = n_taps_from_durations(durations, dt)
        self.dt = float(dt)
        q0 = np.atleast_1d(check_finite(initial, name="initial")).astype(np.float64)
        if q0.ndim != 1:
            msg = f"Expected initial with shape (n_axes,), got {q0.shape}"
            raise ShapeError(msg)
        self.n_axes = q0.size
        self.order = int(self.n_taps.size)
        self._prev_ref = q0.copy()
        # buffer i holds the input of stage i: orders 0..i (stage 0 input: position only)
        self._buf: list[NDArray[np.float64]] = []
        for i, n in enumerate(self.n_taps):
            b = np.zeros((int(n), i + 1, self.n_axes))
            b[:, 0, :] = q0
            self._buf.append(b)
        self._pos = [q0.copy() for _ in range(self.order)]
        # exact mode: the integrated state, orders 0..n-1
        self._state = [q0.copy()] + [
            np.zeros(self.n_axes) for _ in range(self.order - 1)
        ]
        self._ptr = [0] * self.order
        self._k = 0

    def step(self, target: float | npt.ArrayLike) -> NDArray[np.float64]:
        """Advance one sample with the current reference; return shape (n + 1, n_axes).

        Raises
        ------
        ShapeError
            A reference of the wrong size or containing NaN, naming the sample.
        """
        r = np.atleast_1d(np.asarray(target, dtype=np.float64))
        if r.shape != (self.n_axes,) or not np.isfinite(r).all():
            msg = (
                f"sample {self._k}: expected a finite reference of shape ({self.n_axes},), "
                f"got {r.tolist()}"
            )
            raise ShapeError(msg)
        x = self._prev_ref[None, :].copy()  # stage-0 output: orders 0..0
        self._prev_ref = r.copy()
        for i in range(self.order):
            n = int(self.n_taps[i])
            buf = self._buf[i]
            p = self._ptr[i]
            old = buf[p].copy()
            buf[p] = x
            self._ptr[i] = (p + 1) % n
            y = np.empty((i + 2, self.n_axes))
            self._pos[i] = self._pos[i] + (x[0] - old[0]) / n
            y[0] = self._pos[i]
            y[1:] = (x - old) / (n * self.dt)
            x = y
        self._k += 1
        if self.mode == "discrete":
            return x
        n = self.order
        c = x[n]
        if self._k == 1:
            c = np.zeros(self.n_axes)  # no interval before sample 0
        new = [
            self._state[j] + _taylor_increment(self._state, c, j, n, self.dt)
            for j in range(n)
        ]
        if self._k > 1:
            self._state = new
        return np.stack([*self._state, x[n]])

    def run(self, reference: npt.ArrayLike) -> NDArray[np.float64]:
        """Stream a whole reference; shape (n + 1, n_steps, n_axes)."""
        r = np.asarray(reference, dtype=np.float64)
        if r.ndim == 1:
            r = r[:, None]
        return np.stack([self.step(rk) for rk in r], axis=1)
