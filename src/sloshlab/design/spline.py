"""A smooth free-form time law for tilted motions (issue 13, ``shape="spline"``).

Law
---
``s(t) = B(t / T)`` with ``B`` a clamped quintic B-spline on [0, 1] with uniform
interior knots. Its coefficients are ``0, 0, 0, 0, c_1 .. c_(m-1), 1, 1, 1, 1`` with
``c_i`` the normalised cumulative sum of ``m`` positive weights, so:

* ``B`` rises monotonically from 0 to 1 (a B-spline with non-decreasing coefficients is
  non-decreasing): the tray stays on the path;
* ``B', B'', B'''`` vanish at both ends (each end derivative of order ``j`` depends on
  the first / last ``j + 1`` coefficients): rest to rest with zero jerk;
* ``B`` is C4, so the path acceleration is C2: a tilt that follows it has a bounded
  angular acceleration with no extra smoothing (a knot law's ``s_ddot`` jumps).

Optimisation
------------
The variables are ``log T`` and the log weights; the objective is ``T``; the
constraints are the sampled joint-limit margin and the sloshing margins of every
constraint model, as logarithms (:func:`constraint_margins`), from the batched
evaluation. Solver: COBYLA (scipy), as for the knot law, from the best of the warm
starts (uniform weights; the rigid-body knot law's progress at the Greville
abscissae, raw and smoothed by two moving averages of 0.05 s and 0.1 s), each scaled
in ``T`` to the feasibility boundary. The raw knot law starts at full acceleration;
a rest-to-rest spline through it must catch up and doubles ``s_ddot`` near the start
(the scaled fit is ~2.07 s on the lab's arc, the knot law 1.474 s); through the
smoothed law it does not (1.57 s with 40 weights, no tilt).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from sloshlab.design._law import NoFilterLaw
from sloshlab.errors import ConfigError, LimitError

if TYPE_CHECKING:
    from collections.abc import Callable

    from sloshlab.design.ocp import KnotLaw
    from sloshlab.design.optimize import DesignOptions, DesignPath, Evaluation, _Counter

__all__ = [
    "SplineLaw",
    "constraint_margins",
    "spline_from_law",
    "spline_from_progress",
    "spline_optimize",
]

log = logging.getLogger(__name__)

#: Degree of the B-spline.
DEGREE = 5


@dataclass(frozen=True, slots=True)
class SplineLaw(NoFilterLaw):
    """Rest-to-rest law ``s(t) = B(t / T)`` (see the module doc).

    Attributes
    ----------
    total_time : float
        Duration ``T`` [s].
    weights : tuple of float
        ``m >= 1`` positive weights of the coefficient increments [-].
    tilt_factor : float or None
        Tilt compensation factor of this law (``DesignOptions.tilt_free``); None:
        the options' ``tilt``.
    tilt_profile : tuple of float or None
        Progress-varying tilt factor ``k(s)`` (``DesignOptions.tilt_knots``): the
        coefficients, each in [0, 1], of a clamped cubic B-spline of the progress
        ``s`` with uniform knots (so ``k(s)`` stays in [0, 1] and is C2); None: the
        constant ``tilt_factor``.
    """

    total_time: float
    weights: tuple[float, ...]
    tilt_factor: float | None = None
    tilt_profile: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.total_time) and self.total_time > 0):
            msg = f"spline law duration must be > 0 s, got {self.total_time!r}"
            raise ConfigError(msg)
        w = np.asarray(self.weights, dtype=np.float64)
        if w.ndim != 1 or w.size < 1 or not bool((np.isfinite(w) & (w > 0)).all()):
            msg = (
                f"spline law weights must be positive and finite, got {self.weights!r}"
            )
            raise ConfigError(msg)
        if self.tilt_profile is not None:
            k = np.asarray(self.tilt_profile, dtype=np.float64)
            if k.ndim != 1 or k.size < 2 or not bool(((k >= 0) & (k <= 1)).all()):
                msg = (
                    "spline law tilt_profile needs >= 2 values in [0, 1], got "
                    f"{self.tilt_profile!r}"
                )
                raise ConfigError(msg)

    def tilt_factors(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Tilt factor ``k(s)`` at the progress values ``s`` (clipped to [0, 1]) [-].

        Raises
        ------
        ConfigError
            The law has no ``tilt_profile``.
        """
        if self.tilt_profile is None:
            msg = "spline law has no tilt_profile"
            raise ConfigError(msg)
        from scipy.interpolate import BSpline

        c = np.asarray(self.tilt_profile, dtype=np.float64)
        deg = min(3, c.size - 1)
        knots = np.concatenate(
            [np.zeros(deg), np.linspace(0.0, 1.0, c.size - deg + 1), np.ones(deg)]
        )
        k = BSpline(knots, c, deg)(np.clip(s, 0.0, 1.0))
        return np.clip(np.asarray(k, dtype=np.float64), 0.0, 1.0)

    # the FIR attributes read by the report (a spline law has no FIR stages)
    @property
    def durations(self) -> tuple[float, ...]:
        """The duration [s], as a one-stage tuple."""
        return (self.total_time,)

    @property
    def total(self) -> float:
        """Exact duration of the continuous law [s]."""
        return self.total_time

    def coefficients(self) -> NDArray[np.float64]:
        """B-spline coefficients, ``m + 7`` values from 0 to 1."""
        w = np.asarray(self.weights, dtype=np.float64)
        inner = np.cumsum(w)[:-1] / w.sum()
        return np.concatenate([np.zeros(4), inner, np.ones(4)])

    def _spline(self) -> object:
        from scipy.interpolate import BSpline

        c = self.coefficients()
        n_inner = c.size - DEGREE - 1
        knots = np.concatenate(
            [
                np.zeros(DEGREE),
                np.linspace(0.0, 1.0, n_inner + 2),
                np.ones(DEGREE),
            ]
        )
        return BSpline(knots, c, DEGREE, extrapolate=False)

    def scaled(self, lam: float) -> SplineLaw:
        """Return the law with accelerations times ``lam`` (duration / sqrt(lam))."""
        return SplineLaw(
            self.total_time / math.sqrt(lam),
            self.weights,
            self.tilt_factor,
            self.tilt_profile,
        )

    def profile(
        self, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Progress ``s``, ``s_dot`` [1/s] and ``s_ddot`` [1/s^2] sampled at ``dt``."""
        sp = self._spline()
        T = self.total_time
        n = int(math.ceil(T / dt - 1e-9)) + 1
        tau = np.clip(np.arange(n) * dt / T, 0.0, 1.0)
        s = np.asarray(sp(tau), dtype=np.float64)  # type: ignore[operator]
        sd = np.asarray(sp.derivative(1)(tau), dtype=np.float64) / T  # type: ignore[attr-defined]
        sdd = np.asarray(sp.derivative(2)(tau), dtype=np.float64) / T**2  # type: ignore[attr-defined]
        s, sd, sdd = np.nan_to_num(s), np.nan_to_num(sd), np.nan_to_num(sdd)
        s = np.clip(s, 0.0, 1.0)
        s[-1], sd[-1], sdd[-1] = 1.0, 0.0, 0.0
        s[0], sd[0], sdd[0] = 0.0, 0.0, 0.0
        return s, sd, sdd

    def duration(self, dt: float) -> float:
        """Duration of the sampled law [s]."""
        return float((self.profile(dt)[0].shape[0] - 1) * dt)


def spline_from_law(law: KnotLaw | SplineLaw, dt: float, n_weights: int) -> SplineLaw:
    """Spline law through another law's progress at the Greville abscissae."""
    return spline_from_progress(law.profile(dt)[0], dt, n_weights)


def spline_from_progress(
    s: NDArray[np.float64], dt: float, n_weights: int
) -> SplineLaw:
    """Spline law through sampled progress at the Greville abscissae.

    Parameters
    ----------
    s : ndarray, shape (n,)
        Progress from 0 to 1, sampled at ``dt`` from rest to rest [-].
    dt : float
        Sample period [s].
    n_weights : int
        Number of weights of the spline law.

    Returns
    -------
    SplineLaw
        Duration ``(n - 1) dt``; its coefficients are ``s`` at the Greville
        abscissae (made non-decreasing).
    """
    T = (s.shape[0] - 1) * dt
    n_coef = n_weights + 7
    n_inner = n_coef - DEGREE - 1
    knots = np.concatenate(
        [np.zeros(DEGREE), np.linspace(0.0, 1.0, n_inner + 2), np.ones(DEGREE)]
    )
    greville = np.array([knots[i + 1 : i + DEGREE + 1].mean() for i in range(n_coef)])
    c = np.interp(greville * T, np.arange(s.shape[0]) * dt, s)
    c = np.maximum.accumulate(np.clip(c, 0.0, 1.0))
    inner = c[4:-4]
    w = np.diff(np.concatenate([[0.0], inner, [1.0]]))
    w = np.maximum(w, 1e-3 * max(float(w.max()), 1e-9))
    return SplineLaw(T, tuple(float(x) for x in w))


def constraint_margins(
    ev: Evaluation, lim: NDArray[np.float64], margin: float
) -> NDArray[np.float64]:
    """Log margins of every constraint (>= 0: holds).

    The sloshing ones ``log((lim - margin) / peak)`` per model and container, then
    the kinematic one ``-log(max(speed ratio, accel ratio))`` (-1 outside the joint
    position limits or where the IK failed).
    """
    out = [
        np.log((lim - margin) / np.maximum(pk, 1e-6)).ravel()
        for pk in ev.peaks.values()
    ]
    worst = max(ev.speed_ratio, ev.accel_ratio, 1e-6)
    out.append(np.array([-math.log(worst) if ev.position_ok else -1.0]))
    g = np.concatenate(out)
    return np.where(np.isfinite(g), g, -1.0)


def spline_optimize(
    path: DesignPath,
    evaluate: Callable[[Sequence[SplineLaw]], list[Evaluation]],
    opts: DesignOptions,
    lim: NDArray[np.float64],
    warm: Sequence[SplineLaw],
    counter: _Counter,
) -> tuple[SplineLaw, Evaluation]:
    """Shortest spline law under the sampled constraints (COBYLA).

    Parameters
    ----------
    path : DesignPath
    evaluate : callable
        ``evaluate(laws) -> list of Evaluation`` on the problem (with or without the
        sloshing models: the bound uses the joint limits alone).
    opts : DesignOptions
        ``ocp_iterations``, ``ocp_trust_radius``, ``ocp_restarts``, ``margin``.
    lim : ndarray, shape (n_containers,)
        Limit per container [m].
    warm : sequence of SplineLaw
        Warm starts (all with the same number of weights), each scaled in ``T`` to
        the feasibility boundary first.
    counter : _Counter

    Returns
    -------
    tuple of (SplineLaw, Evaluation)
        The shortest feasible law seen, scaled to the feasibility boundary.

    Raises
    ------
    LimitError
        No warm start has a feasible scaling.
    """
    from sloshlab.design.ocp import cobyla_restarts, shortest_scaling

    starts: list[tuple[SplineLaw, Evaluation]] = []
    for w in warm:
        try:
            law, ev = shortest_scaling(path, evaluate, opts, w, counter)
        except LimitError:
            continue
        starts.append((law, ev))
    if not starts:
        msg = "spline law: no warm start has a feasible scaling"
        raise LimitError(msg)
    best = min(starts, key=lambda le: le[1].duration)
    log.info("spline warm start: %.3f s", best[1].duration)
    record: list[tuple[float, SplineLaw, Evaluation]] = [
        (best[1].duration, best[0], best[1])
    ]
    cache: dict[bytes, NDArray[np.float64]] = {}

    free = opts.tilt_free and opts.tilt is not None
    nk = opts.tilt_knots if opts.tilt is not None else 0
    nw = len(best[0].weights)

    def law_of(x: NDArray[np.float64]) -> SplineLaw:
        kx = np.clip(x[1 + nw : 1 + nw + nk], 0.0, 1.0)
        return SplineLaw(
            float(math.exp(x[0])),
            tuple(float(v) for v in np.exp(x[1 : 1 + nw])),
            float(np.clip(x[-1], 0.0, 1.0)) if free else None,
            tuple(float(v) for v in kx) if nk else None,
        )

    def cons(x: NDArray[np.float64]) -> NDArray[np.float64]:
        key = x.tobytes()
        if key not in cache:
            ev = evaluate([law_of(x)])[0]
            counter.n += 1
            cache[key] = constraint_margins(ev, lim, opts.margin)
            if ev.feasible:
                record.append((ev.duration, law_of(x), ev))
        return cache[key]

    def x_of(law: SplineLaw) -> NDArray[np.float64]:
        w = np.asarray(law.weights, dtype=np.float64)
        x = np.concatenate([[math.log(law.total_time)], np.log(w / w.mean())])
        if nk:
            prof = law.tilt_profile
            k0 = opts.tilt if opts.tilt is not None else 0.0
            x = np.append(
                x, prof if prof is not None and len(prof) == nk else [k0] * nk
            )
        if free:
            k = law.tilt_factor if law.tilt_factor is not None else opts.tilt
            x = np.append(x, float(k if k is not None else 0.0))
        return x

    cobyla_restarts(
        lambda x: math.exp(float(x[0])),
        x_of(best[0]),
        lambda start: (
            [(start[0] - 1.5, start[0] + 0.5)]
            + [(-4.0, 4.0)] * nw
            + [(0.0, 1.0)] * nk
            + ([(0.0, 1.0)] if free else [])
        ),
        [{"type": "ineq", "fun": cons}],
        opts,
        lambda: x_of(min(record, key=lambda r: r[0])[1]),
        "spline",
    )
    dur, law, ev = min(record, key=lambda r: r[0])
    scaled = shortest_scaling(path, evaluate, opts, law, counter)
    if scaled[1].duration < dur:
        return scaled
    return law, ev
