"""The one joint trajectory type: time stamps, joint angles and optional derivatives.

:class:`JointTrajectory` is what every layer passes around when it means "the arm's six
joints as a function of time": a joint file read from disk
(:func:`sloshlab.trajectory.read_joint_csv`), a joint move
(:func:`sloshlab.trajectory.joint_move`), the IK solution of a pose path
(:class:`sloshlab.robots.JointPath`, which adds the IK branch of each sample) and a
trajectory validated for streaming (:class:`sloshlab.execution.ValidatedTrajectory`,
which adds the stream period, the joint names and the check's warnings). Those wrappers
*hold* a ``JointTrajectory`` (``.trajectory``) instead of deriving from it: what they add
is a statement about these very samples (this branch was chosen, this check passed), and
a subclass would carry the statement over to a trajectory built from it with other
samples (``dataclasses.replace``), where it no longer holds.

It lives in the base so that ``robots/`` (which may import only the base) can return it;
``sloshlab.trajectory`` re-exports it.

The samples are checked once, at construction: shapes, finiteness and strictly
increasing time, with a :class:`~sloshlab.errors.ShapeError` naming the sample (and the
joint) that breaks the rule. Arrays are stored as float64 without a copy when they
already are float64; do not modify them afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import LimitError, ShapeError

__all__ = ["N_JOINTS", "JointTrajectory"]

#: Joints of the arms sloshlab drives (Comau Smart SiX, Racer5).
N_JOINTS = 6
#: Relative spread of the sample steps below which the grid counts as uniform (the
#: execution layer's rule: 1e-6 of the step).
UNIFORM_RTOL = 1e-6
#: Distance [s] outside ``[t[0], t[-1]]`` that :meth:`JointTrajectory.at` still treats
#: as the end point (rounding of a time computed as ``t0 + duration``).
SPAN_ATOL = 1e-9


def _as_float_array(value: object, name: str) -> NDArray[np.float64]:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        msg = f"joint trajectory: {name} must be numeric ({err})"
        raise ShapeError(msg) from err


def _check_finite(arr: NDArray[np.float64], name: str, unit: str) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f"sample {idx[0]}" + (f", joint {idx[1] + 1}" if arr.ndim == 2 else "")
        msg = (
            f"joint trajectory: {name} at {where} is {arr[idx]} {unit} "
            "(NaN or infinite)"
        )
        raise ShapeError(msg)


@dataclass(frozen=True, slots=True)
class JointTrajectory:
    """A joint trajectory sampled in time, with optional speeds and accelerations.

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Strictly increasing time stamps [s]; ``n_steps >= 1``.
    q : ndarray, shape (n_steps, 6)
        Joint positions [rad] in the controller convention.
    qd : ndarray, shape (n_steps, 6), or None
        Joint speeds [rad/s] at the samples, when known (a generated move); None for a
        trajectory read from a file.
    qdd : ndarray, shape (n_steps, 6), or None
        Joint accelerations [rad/s^2] at the samples, when known.

    Raises
    ------
    ShapeError
        At construction: a wrong shape, a NaN or infinite value (naming the sample and
        the joint), or a time stamp that does not strictly increase (naming the sample
        and both times).

    Examples
    --------
    >>> import numpy as np
    >>> jt = JointTrajectory(t=np.array([0.0, 1.0]), q=np.array([[0.0] * 6, [1.0] * 6]))
    >>> jt.at(0.25).tolist(), jt.duration, jt.dt
    ([0.25, 0.25, 0.25, 0.25, 0.25, 0.25], 1.0, 1.0)
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64] | None = None
    qdd: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        t = _as_float_array(self.t, "t")
        q = _as_float_array(self.q, "q")
        if t.ndim != 1 or t.shape[0] < 1:
            msg = f"joint trajectory: expected time stamps of shape (n_steps,) with n_steps >= 1, got {t.shape}"
            raise ShapeError(msg)
        n = t.shape[0]
        if q.shape != (n, N_JOINTS):
            msg = f"joint trajectory: expected q of shape ({n}, {N_JOINTS}) for {n} time stamps, got {q.shape}"
            raise ShapeError(msg)
        _check_finite(t, "time", "s")
        _check_finite(q, "joint angle", "rad")
        back = np.flatnonzero(~(np.diff(t) > 0))
        if back.size:
            k = int(back[0]) + 1
            word = "repeats" if t[k] == t[k - 1] else "goes back"
            msg = (
                f"joint trajectory: time must strictly increase; sample {k} has "
                f"t = {float(t[k])!r} s after {float(t[k - 1])!r} s (time {word})"
            )
            raise ShapeError(msg)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", q)
        for name, unit in (("qd", "rad/s"), ("qdd", "rad/s^2")):
            value = getattr(self, name)
            if value is None:
                continue
            arr = _as_float_array(value, name)
            if arr.shape != q.shape:
                msg = f"joint trajectory: expected {name} of the shape of q {q.shape}, got {arr.shape}"
                raise ShapeError(msg)
            _check_finite(
                arr, "joint speed" if name == "qd" else "joint acceleration", unit
            )
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time span ``t[-1] - t[0]`` [s] (0 for a single sample)."""
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float | None:
        """Sample period [s] when the samples are uniformly spaced, else None.

        Uniform means every step is within 1e-6 of the first one (relative); the value
        is the first step ``t[1] - t[0]``. None also for a single sample.
        """
        if self.t.shape[0] < 2:
            return None
        steps = np.diff(self.t)
        step = float(steps[0])
        if float(np.abs(steps - step).max()) > UNIFORM_RTOL * step:
            return None
        return step

    def at(self, t: npt.ArrayLike, *, clamp: bool = False) -> NDArray[np.float64]:
        """Return the joint angles at time(s) ``t``, interpolated between the samples.

        With speeds (``qd`` not None) the interpolation is the cubic Hermite spline
        through ``(t_k, q_k, qd_k)``: C^1, exact for motions that are cubic between
        samples. Without speeds it is linear, the interpolation that never overshoots
        the samples (a joint file's corners are kept, no speed is invented). Both give
        ``q_k`` exactly at ``t_k``.

        Parameters
        ----------
        t : float or array-like, shape (m,)
            Query time(s) [s], on the trajectory's clock.
        clamp : bool, optional
            False (default): a time outside ``[t[0], t[-1]]`` by more than 1e-9 s is an
            error. True: such times give the first or last sample (the arm holds the
            end configuration).

        Returns
        -------
        ndarray, shape (6,) or (m, 6)
            Joint angles [rad].

        Raises
        ------
        LimitError
            A time outside the span (``clamp=False``), naming it and the span.
        ShapeError
            A query time that is NaN or infinite.
        """
        tq = _as_float_array(t, "query time")
        if not np.isfinite(tq).all():
            msg = f"joint trajectory: query time {tq.ravel()[~np.isfinite(tq.ravel())][0]} is NaN or infinite"
            raise ShapeError(msg)
        t0, t1 = float(self.t[0]), float(self.t[-1])
        if not clamp:
            outside = (tq < t0 - SPAN_ATOL) | (tq > t1 + SPAN_ATOL)
            if outside.any():
                bad = float(tq.ravel()[np.flatnonzero(outside.ravel())[0]])
                msg = (
                    f"joint trajectory: time {bad!r} s is outside the trajectory's span "
                    f"[{t0!r}, {t1!r}] s; pass clamp=True to hold the end samples"
                )
                raise LimitError(msg)
        tq = np.clip(tq, t0, t1)
        if self.t.shape[0] == 1:
            return np.array(np.broadcast_to(self.q[0], (*tq.shape, N_JOINTS)))
        i = np.clip(np.searchsorted(self.t, tq, side="right") - 1, 0, len(self) - 2)
        h = (self.t[i + 1] - self.t[i])[..., None]
        s = ((tq - self.t[i])[..., None]) / h
        q0, q1 = self.q[i], self.q[i + 1]
        if self.qd is None:
            return np.asarray((1.0 - s) * q0 + s * q1, dtype=np.float64)
        s2, s3 = s * s, s * s * s
        out = (
            (2.0 * s3 - 3.0 * s2 + 1.0) * q0
            + (s3 - 2.0 * s2 + s) * h * self.qd[i]
            + (3.0 * s2 - 2.0 * s3) * q1
            + (s3 - s2) * h * self.qd[i + 1]
        )
        return np.asarray(out, dtype=np.float64)
