"""Minimum-time law along the path by optimal control (issue 13, ``shape="ocp"``).

Formulation
-----------
The path ``q(s)`` is fixed (:class:`~sloshlab.design.optimize.DesignPath`); the
decision variables are the squared path speed ``b = s_dot^2`` at ``N + 1`` knots
``s_0 = 0 < ... < s_N = 1``, with ``b_0 = b_N = 0`` (rest to rest). Between knots
``b`` is linear in ``s``, so the path acceleration ``s_ddot = b'(s) / 2`` is constant
on each segment and the law is exact and analytic (:class:`KnotLaw`): the segment
time is ``2 ds / (sqrt(b_i) + sqrt(b_i+1))``.

* Objective: the duration, ``sum_i 2 ds_i / (sqrt(b_i) + sqrt(b_i+1))`` (analytic
  gradient).
* Joint speed and acceleration limits are *linear* in ``b``: ``q'(s)^2 b <= v_max^2``
  and ``|q''(s) b + q'(s) b'/2| <= a_max``, imposed at ``n_sub + 1`` points of each
  segment with ``q'``, ``q''`` from the path's cubic spline (analytic Jacobian).
* Every container's predicted peak, for every constraint model (and robust
  variant), ``log((eta_lim - margin) / peak) >= 0``, from the batched models
  (:func:`~sloshlab.design.optimize.evaluate_candidates`). Variables are
  ``y = log(b / b_rigid)``.

Solver: :func:`scipy.optimize.minimize` with ``COBYLA`` (default: derivative-free,
with a trust region), or ``SLSQP`` with a forward finite-difference Jacobian of the
peaks (all ``N - 1`` perturbed laws in one batched model call). On the lab's arc the
peaks are smooth only on a tiny scale and SLSQP's steps land far outside the limit
(docs/notes/issue-13.md), so COBYLA is the default. The rigid-body bound (joint
limits only, a TOPP-style free-form law) is the same problem without the sloshing
constraint, started from the :func:`scipy.optimize.linprog` solution that maximises
``sum b ds``. Every result is re-checked on the sampled motion (500 Hz) and scaled
``b -> lambda b`` to the feasibility boundary: accelerations scale with ``lambda``,
speeds with ``sqrt(lambda)``, the duration with ``1 / sqrt(lambda)``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from sloshlab.design._law import NoFilterLaw
from sloshlab.errors import LimitError

if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import TypeAlias

    from sloshlab.design.optimize import (
        DesignOptions,
        DesignPath,
        Evaluation,
        _Counter,
    )
    from sloshlab.sloshing.tray import Tray

    #: Evaluates laws on one problem (path, tray, options bound).
    Evaluate: TypeAlias = "Callable[[Sequence[KnotLaw]], list[Evaluation]]"

__all__ = ["KnotLaw", "knot_law_from_profile", "ocp_optimize", "rigid_body_bound"]

log = logging.getLogger(__name__)


class _Scalable(Protocol):
    """A law that can be sampled and scaled in time (a knot or a spline law)."""

    @property
    def total(self) -> float: ...

    def scaled(self, lam: float) -> _Scalable: ...

    def profile(
        self, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...


_L = TypeVar("_L", bound=_Scalable)


#: Lower bound of the interior ``b`` relative to the rigid-body optimum (keeps every
#: segment time finite).
_X_MIN = 1e-3

#: Start of the duration scan of a law with a free orientation, relative to its
#: untilted kinematic scaling.
_ORIENTED_START = 0.8

#: Warm starts of the free orientation besides zero tilt: the compensation tilt
#: (factor, first) of the best untilted start at its own duration (None) or of the
#: rigid-body law scaled to that many times its duration, projected on the
#: orientation splines. On the lab's arc (TCP pivot) adding (1, 1.15) and (1, 1.3)
#: made the optimum longer (1.812 s against 1.758 s): COBYLA is local.
ORIENTATION_WARM: tuple[tuple[float, float | None], ...] = ((0.5, None), (1.0, None))


@dataclass(frozen=True, slots=True)
class KnotLaw(NoFilterLaw):
    """Rest-to-rest law with ``s_dot^2`` piecewise linear in ``s`` (see module doc).

    Attributes
    ----------
    knots : tuple of float
        Path progress at the knots, strictly increasing from 0 to 1, N + 1 values.
    b : tuple of float
        ``s_dot^2`` at the knots [1/s^2]; first and last 0, the others > 0.
    orientation : tuple of float or None
        Free tray orientation along the progress (``DesignOptions.orientation``):
        the interior coefficients of the two tilt-angle splines [rad]
        (:func:`sloshlab.design.orientation.orientation_angles`); None: the path's
        orientation. A function of ``s``, so scaling the law keeps it.
    """

    knots: tuple[float, ...]
    b: tuple[float, ...]
    orientation: tuple[float, ...] | None = None

    # the FIR attributes read by the report (a knot law has no FIR stages)
    @property
    def durations(self) -> tuple[float, ...]:
        """Segment durations [s] (N values)."""
        return tuple(float(x) for x in self._segments()[0])

    def _segments(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        s = np.asarray(self.knots, dtype=np.float64)
        v = np.sqrt(np.maximum(np.asarray(self.b, dtype=np.float64), 0.0))
        ds = np.diff(s)
        tau = 2.0 * ds / (v[:-1] + v[1:])
        acc = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * ds)
        return tau, acc, v

    @property
    def total(self) -> float:
        """Exact duration of the continuous law [s]."""
        return float(self._segments()[0].sum())

    def scaled(self, lam: float) -> KnotLaw:
        """Return the law with ``b`` times ``lam`` (duration divided by ``sqrt(lam)``)."""
        return KnotLaw(
            self.knots, tuple(float(x) * lam for x in self.b), self.orientation
        )

    def profile(
        self, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Progress ``s``, ``s_dot`` [1/s] and ``s_ddot`` [1/s^2] sampled at ``dt``.

        The samples after the exact end time are at rest at ``s = 1``.
        """
        tau, acc, v = self._segments()
        s = np.asarray(self.knots, dtype=np.float64)
        tk = np.concatenate([[0.0], np.cumsum(tau)])
        end = float(tk[-1])
        n = int(math.ceil(end / dt - 1e-9)) + 1
        t = np.arange(n) * dt
        seg = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, tau.shape[0] - 1)
        r = t - tk[seg]
        sd = np.maximum(v[seg] + acc[seg] * r, 0.0)
        sp = np.minimum(s[seg] + v[seg] * r + 0.5 * acc[seg] * r**2, 1.0)
        sdd = acc[seg].copy()
        rest = t >= end
        sp[rest], sd[rest], sdd[rest] = 1.0, 0.0, 0.0
        return sp, sd, sdd

    def duration(self, dt: float) -> float:
        """Duration of the sampled law [s]."""
        return float((self.profile(dt)[0].shape[0] - 1) * dt)


def knot_law_from_profile(
    s: NDArray[np.float64], sd: NDArray[np.float64], knots: NDArray[np.float64]
) -> KnotLaw:
    """Knot law through a sampled law's ``s_dot^2`` (a warm start from an FIR law)."""
    keep = np.concatenate([[True], np.diff(s) > 1e-12])
    b = np.interp(knots, s[keep], sd[keep] ** 2)
    b[0] = b[-1] = 0.0
    b[1:-1] = np.maximum(b[1:-1], 1e-9)
    return KnotLaw(tuple(float(x) for x in knots), tuple(float(x) for x in b))


def _duration_and_grad(
    b: NDArray[np.float64], ds: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    v = np.sqrt(np.maximum(b, 1e-300))
    den = v[:-1] + v[1:]
    total = float((2.0 * ds / den).sum())
    g = np.zeros_like(b)
    term = -2.0 * ds / den**2
    g[:-1] += term / (2.0 * v[:-1])
    g[1:] += term / (2.0 * v[1:])
    return total, g


def _kinematic_rows(
    path: DesignPath,
    knots: NDArray[np.float64],
    speed_factor: float,
    accel: NDArray[np.float64] | None,
    n_sub: int,
    shrink: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rows ``A b <= c`` of the joint speed and acceleration limits (all N + 1 b)."""
    sp = path._spline
    robot = path.robot
    n = knots.shape[0]
    rows: list[NDArray[np.float64]] = []
    rhs: list[NDArray[np.float64]] = []
    u = np.linspace(0.0, 1.0, n_sub + 1)
    vlim = shrink * robot.velocity_limits / speed_factor
    for i in range(n - 1):
        ds = knots[i + 1] - knots[i]
        sx = knots[i] + u * ds
        d1 = sp(sx, 1)  # (p, 6)
        d2 = sp(sx, 2)
        for k in range(u.shape[0]):
            r = np.zeros((6, n))
            r[:, i] = d1[k] ** 2 * (1 - u[k])
            r[:, i + 1] = d1[k] ** 2 * u[k]
            rows.append(r)
            rhs.append(vlim**2)
            if accel is not None:
                ra = np.zeros((6, n))
                ra[:, i] = d2[k] * (1 - u[k]) - d1[k] / (2 * ds)
                ra[:, i + 1] = d2[k] * u[k] + d1[k] / (2 * ds)
                rows.extend([ra, -ra])
                rhs.extend([shrink * accel, shrink * accel])
    A = np.concatenate(rows)
    c = np.concatenate(rhs)
    live = np.abs(A).max(axis=1) > 1e-12 * max(float(np.abs(A).max()), 1e-300)
    return A[live], c[live]


def _accel_limits(path: DesignPath, opts: DesignOptions) -> NDArray[np.float64] | None:
    robot = path.robot
    if not opts.accel_limits or robot.acceleration_limits is None:
        return None
    return np.asarray(robot.acceleration_limits * opts.accel_factor, dtype=np.float64)


def _kin_fix(path: DesignPath, law: _L, opts: DesignOptions) -> _L:
    """Scale ``b`` so that the sampled motion respects the joint limits exactly."""
    _q, qd, qdd = path.joints(*law.profile(opts.dt))
    vr = float((np.abs(qd) / (path.robot.velocity_limits / opts.speed_factor)).max())
    acc = _accel_limits(path, opts)
    ar = 0.0 if acc is None else float((np.abs(qdd) / acc).max())
    worst = max(vr**2, ar)
    return law.scaled(0.9995 / worst) if worst > 0.9995 else law  # type: ignore[return-value]


def rigid_body_bound(
    path: DesignPath, opts: DesignOptions, *, n_knots: int = 60, n_sub: int = 4
) -> KnotLaw:
    """Time-optimal law along the path under the joint limits alone (TOPP-style).

    Parameters
    ----------
    path : DesignPath
    opts : DesignOptions
        ``speed_factor``, ``accel_limits``, ``accel_factor`` and ``dt`` are used.
    n_knots : int, optional
        Number of segments N.
    n_sub : int, optional
        Constraint points per segment minus one.

    Returns
    -------
    KnotLaw
        Re-checked on the sampled motion (scaled to the limits where needed).
    """
    from scipy.optimize import linprog, minimize

    knots = np.linspace(0.0, 1.0, n_knots + 1)
    ds = np.diff(knots)
    A, c = _kinematic_rows(
        path,
        knots,
        opts.speed_factor,
        _accel_limits(path, opts),
        n_sub,
        0.998,
    )
    n = knots.shape[0]
    w = np.zeros(n)
    w[:-1] += ds / 2
    w[1:] += ds / 2
    bounds = [(0.0, 0.0)] + [(0.0, None)] * (n - 2) + [(0.0, 0.0)]
    lp = linprog(-w, A_ub=A, b_ub=c, bounds=bounds, method="highs")
    if lp.status != 0:
        msg = f"rigid-body bound: the linear program failed ({lp.message})"
        raise LimitError(msg)
    b_lp = np.asarray(lp.x, dtype=np.float64)
    ref = np.maximum(b_lp[1:-1], 1e-9)

    def full(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.concatenate([[0.0], x * ref, [0.0]])

    def fun(x: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        total, g = _duration_and_grad(full(x), ds)
        return total, g[1:-1] * ref

    Ai = A[:, 1:-1] * ref
    res = minimize(
        fun,
        np.ones(n - 2),
        jac=True,
        method="SLSQP",
        bounds=[(_X_MIN, 10.0)] * (n - 2),
        constraints=[
            {"type": "ineq", "fun": lambda x: c - Ai @ x, "jac": lambda x: -Ai}
        ],
        options={"maxiter": 200, "ftol": 1e-9},
    )
    x = res.x if bool(((c - Ai @ res.x) >= -1e-9).all()) else np.ones(n - 2)
    law = KnotLaw(tuple(knots), tuple(float(v) for v in full(x)))
    return _kin_fix(path, law, opts)


def _margins(
    ev: Evaluation, lim: NDArray[np.float64], margin: float
) -> NDArray[np.float64]:
    """Relative sloshing margins ``(lim - margin - peak) / lim``, flattened."""
    out = [((lim - margin - pk) / lim).ravel() for pk in ev.peaks.values()]
    g = np.concatenate(out) if out else np.zeros(0)
    return np.where(np.isfinite(g), g, -1.0)


def _log_margins(
    ev: Evaluation, lim: NDArray[np.float64], margin: float
) -> NDArray[np.float64]:
    """Log sloshing margins ``log((lim - margin) / peak)``, flattened (>= 0: holds)."""
    out = [
        np.log((lim - margin) / np.maximum(pk, 1e-6)).ravel()
        for pk in ev.peaks.values()
    ]
    g = np.concatenate(out) if out else np.zeros(0)
    return np.where(np.isfinite(g), g, -1.0)


def shortest_scaling(
    path: DesignPath,
    evaluate: Callable[[Sequence[_L]], list[Evaluation]],
    opts: DesignOptions,
    law: _L,
    counter: _Counter,
) -> tuple[_L, Evaluation]:
    """Shortest feasible ``lambda``-scaling of a law shape (grid scan + brentq).

    ``evaluate`` evaluates laws on the problem (``evaluate_candidates`` with the path,
    tray and options bound).

    Returns
    -------
    tuple of (KnotLaw, Evaluation)

    Raises
    ------
    LimitError
        No feasible scaling up to 30 times the kinematic duration.
    """
    from scipy.optimize import brentq

    law = _kin_fix(path, law, opts)
    t0 = law.total
    if getattr(law, "orientation", None) is not None:
        # the untilted joints' limits do not bound a turned tray: start lower
        t0 *= _ORIENTED_START

    def at(total: float) -> _L:
        return law.scaled((t0 / total) ** 2)  # type: ignore[return-value]

    step = opts.grid_step
    dt = opts.dt
    prev: tuple[float, object] | None = None
    lo = t0
    for _block in range(8):
        totals = [lo * (1 + step) ** k for k in range(8)]
        evs = evaluate([at(x) for x in totals])
        counter.n += len(totals)
        for x, ev in zip(totals, evs, strict=True):
            if ev.feasible:
                if prev is None:
                    return at(x), ev

                def h(total: float) -> float:
                    counter.n += 1
                    e = evaluate([at(total)])[0]
                    return e.margin

                a = prev[0]
                try:
                    root = float(brentq(h, a, x, xtol=dt, maxiter=30))
                except ValueError:
                    root = x
                for y in (root, root + dt, root + 3 * dt):
                    if a < y < x:
                        e = evaluate([at(y)])[0]
                        counter.n += 1
                        if e.feasible:
                            return at(y), e
                return at(x), ev
            prev = (x, ev)
        lo = totals[-1] * (1 + step)
        if lo > 30 * t0:
            break
    msg = (
        f"no feasible scaling of the optimal-control law up to {lo:.2f} s: the "
        "sloshing limit or the joint limits cannot be met"
    )
    raise LimitError(msg)


def cobyla_restarts(
    objective: Callable[[NDArray[np.float64]], float],
    start: NDArray[np.float64],
    bounds: Callable[[NDArray[np.float64]], list[tuple[float, float]]],
    constraints: list[dict[str, object]],
    opts: DesignOptions,
    restart_from: Callable[[], NDArray[np.float64] | None],
    name: str,
) -> NDArray[np.float64]:
    """COBYLA from ``start``, then ``opts.ocp_restarts`` times from ``restart_from()``.

    Each run has its own ``opts.ocp_iterations`` budget and ``0.3`` times the previous
    trust radius (``opts.ocp_trust_radius`` first); ``bounds(start)`` gives each
    run's box, ``restart_from()`` the next start (None: the last run's start again).

    Returns
    -------
    ndarray
        The last run's final point.
    """
    from scipy.optimize import minimize

    for k in range(1 + opts.ocp_restarts):
        res = minimize(
            objective,
            start,
            method="COBYLA",
            bounds=bounds(start),
            constraints=constraints,
            options={
                "maxiter": opts.ocp_iterations,
                "rhobeg": opts.ocp_trust_radius * 0.3**k,
                "tol": 1e-3,
            },
        )
        log.info("%s COBYLA: %s (%d evaluations)", name, res.message, res.nfev)
        nxt = restart_from()
        if nxt is not None:
            start = nxt
    return np.asarray(res.x, dtype=np.float64)


def compensation_orientation(
    path: DesignPath, tray: Tray, law: KnotLaw, opts: DesignOptions, factor: float
) -> tuple[float, ...]:
    """Project a law's acceleration-compensation tilt on the free orientation.

    The tilt of :func:`sloshlab.design.tilt.tilted_poses` (factor ``factor``,
    smoothing ``opts.tilt_smoothing``, about the compensation point) of the law's
    untilted motion, fitted by least squares on the orientation splines
    (:func:`sloshlab.design.orientation.orientation_fit`), clipped to
    ``opts.orientation_bound``. A warm start of ``orientation="free"``.
    """
    from sloshlab.design.orientation import orientation_fit
    from sloshlab.design.tilt import compensation_point, smoothing_samples, tilted_poses

    dt = opts.dt
    sp, sd, sdd = law.profile(dt)
    lead = smoothing_samples(opts.tilt_smoothing, dt) if opts.tilt_smoothing else 1
    S = np.concatenate([np.zeros(lead), sp, np.ones(lead)])
    SD = np.concatenate([np.zeros(lead), sd, np.zeros(lead)])
    SDD = np.concatenate([np.zeros(lead), sdd, np.zeros(lead)])
    q, _qd, _qdd = path.joints(S[None], SD[None], SDD[None])
    T = path.robot.fk(q) @ path.flange2tcp
    Tt, _angle, ok = tilted_poses(
        T, dt, compensation_point(tray), np.array([[factor]]), opts.tilt_smoothing
    )
    if not bool(ok[0]):
        return (0.0,) * (2 * opts.orientation_knots)
    c = orientation_fit(S, T[0], Tt[0], opts.orientation_knots)
    ob = opts.orientation_bound
    return tuple(float(x) for x in np.clip(c, -ob, ob))


def ocp_optimize(
    path: DesignPath,
    tray: Tray,
    evaluate: Evaluate,
    opts: DesignOptions,
    warm: Sequence[KnotLaw],
    bound: KnotLaw,
    counter: _Counter,
    *,
    orientations: Sequence[tuple[float, ...]] = (),
) -> tuple[KnotLaw, Evaluation]:
    """Minimum-time knot law under the joint limits and the sloshing constraint.

    Parameters
    ----------
    path : DesignPath
    tray : Tray
    evaluate : callable
        ``evaluate(laws) -> list of Evaluation`` on this path, tray and options.
    opts : DesignOptions
        ``ocp_knots``, ``ocp_iterations``, ``ocp_fd_step`` set the problem size.
    warm : sequence of KnotLaw
        Warm starts (any knots); each is scaled to feasibility and the shortest wins.
        With ``opts.orientation == "free"`` each is tried with zero tilt, with its
        own ``orientation`` (if any), with every ``orientations`` entry and with the
        compensation tilts of :data:`ORIENTATION_WARM`; the orientation
        coefficients join the variables (COBYLA), and the sampled joint-limit
        margin replaces the linear rows (they hold for the untilted path only).
    bound : KnotLaw
        Rigid-body optimum on the same knots (the variable scaling ``x = b / b_ref``).
    counter : _Counter
        Counts candidate evaluations.

    Returns
    -------
    tuple of (KnotLaw, Evaluation)
        The shortest feasible law seen (re-evaluated on the sampled motion), scaled to
        the feasibility boundary.
    """
    from scipy.optimize import minimize

    knots = np.asarray(bound.knots)
    n = knots.shape[0]
    ds = np.diff(knots)
    ref = np.maximum(np.asarray(bound.b)[1:-1], 1e-9)
    free = opts.orientation == "free"
    n_o = 2 * opts.orientation_knots if free else 0
    zero = (0.0,) * n_o if free else None
    shapes = []
    for w in warm:
        wb = np.interp(knots, np.asarray(w.knots), np.asarray(w.b))
        wb[0] = wb[-1] = 0.0
        wb[1:-1] = np.maximum(wb[1:-1], _X_MIN * ref)
        shapes.append((tuple(float(v) for v in wb), w.orientation))
    starts = [
        shortest_scaling(path, evaluate, opts, KnotLaw(tuple(knots), wb), counter)
        for wb, _o in shapes
    ]
    if free:
        # zero tilt (above), the starts' own, the given ones, and the compensation
        # tilt of the best untilted start, projected on the orientation splines
        top = min(starts, key=lambda le: le[1].duration)[0]
        extra = [
            *(o for _wb, o in shapes if o is not None),
            *orientations,
            *(
                compensation_orientation(
                    path,
                    tray,
                    top if r is None else bound.scaled(1.0 / r**2),
                    opts,
                    k,
                )
                for k, r in ORIENTATION_WARM
            ),
        ]
        for o in extra:
            if len(o) != n_o:
                msg = f"orientation warm start has {len(o)} coefficients, not {n_o}"
                raise LimitError(msg)
            for wb, _o in shapes:
                try:
                    starts.append(
                        shortest_scaling(
                            path,
                            evaluate,
                            opts,
                            KnotLaw(tuple(knots), wb, tuple(o)),
                            counter,
                        )
                    )
                except LimitError:
                    continue
    starts = [
        (le[0], le[1])
        if not free or le[0].orientation is not None
        else (
            KnotLaw(le[0].knots, le[0].b, zero),
            le[1],
        )
        for le in starts
    ]
    best = min(starts, key=lambda le: le[1].duration)
    log.info("OCP warm start: %.3f s", best[1].duration)
    A, c = _kinematic_rows(
        path,
        knots,
        opts.speed_factor,
        _accel_limits(path, opts),
        4,
        0.998,
    )
    Ai = A[:, 1:-1] * ref
    lim = np.array(
        [opts.eta_lim if c.eta_lim is None else c.eta_lim for c in tray.containers]
    )
    margin = opts.margin
    h = opts.ocp_fd_step
    cache: dict[bytes, NDArray[np.float64]] = {}
    record: list[tuple[float, KnotLaw, Evaluation]] = []

    # variables y = log(b / b_ref): the quasi-static peaks grow like a power of b,
    # so log(peak) is close to linear in y and the SLSQP linearisation holds
    # with a free orientation the variables are (y, orientation coefficients)
    def law_of(y: NDArray[np.float64]) -> KnotLaw:
        b = np.concatenate([[0.0], np.exp(y[: n - 2]) * ref, [0.0]])
        o = tuple(float(v) for v in y[n - 2 :]) if free else None
        return KnotLaw(tuple(knots), tuple(float(v) for v in b), o)

    def note(y: NDArray[np.float64], ev: Evaluation) -> NDArray[np.float64]:
        g = _log_margins(ev, lim, margin)
        if opts.tilt is not None or free:
            # the tilt's wrist motion is not in the linear rows: the sampled
            # kinematic margin joins the constraint
            worst = max(ev.speed_ratio, ev.accel_ratio, 1e-6)
            g = np.append(g, -math.log(worst) if ev.position_ok else -1.0)
        cache[y.tobytes()] = g
        if ev.feasible:
            record.append((ev.duration, law_of(y), ev))
        return g

    def slosh(y: NDArray[np.float64]) -> NDArray[np.float64]:
        key = y.tobytes()
        if key not in cache:
            ev = evaluate([law_of(y)])[0]
            counter.n += 1
            note(y, ev)
        return cache[key]

    def slosh_jac(y: NDArray[np.float64]) -> NDArray[np.float64]:
        ys = [y.copy()]
        for i in range(n - 2):
            yi = y.copy()
            yi[i] += h if yi[i] + h <= y_hi else -h
            ys.append(yi)
        evs = evaluate([law_of(v) for v in ys])
        counter.n += len(ys)
        g0 = note(y, evs[0])
        J = np.empty((g0.shape[0], n - 2))
        for i in range(n - 2):
            gi = _log_margins(evs[i + 1], lim, margin)
            J[:, i] = (gi - g0) / (ys[i + 1][i] - y[i])
        return J

    def fun(y: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        x = np.exp(y[: n - 2])
        b = np.concatenate([[0.0], x * ref, [0.0]])
        total, g = _duration_and_grad(b, ds)
        return total, np.concatenate([g[1:-1] * ref * x, np.zeros(n_o)])

    y_lo, y_hi = math.log(_X_MIN), math.log(10.0)
    ob = opts.orientation_bound

    def variables(law: KnotLaw) -> NDArray[np.float64]:
        y = np.log(np.clip(np.asarray(law.b)[1:-1] / ref, _X_MIN, 10.0))
        o = np.clip(np.asarray(law.orientation or (), dtype=np.float64), -ob, ob)
        return np.concatenate([y, o])

    y0 = variables(best[0])
    box = [(y_lo, y_hi)] * (n - 2) + [(-ob, ob)] * n_o
    if opts.ocp_solver == "cobyla":
        # derivative-free, with its own trust region (rhobeg in log s_dot^2 and in
        # rad of the orientation); one model call per point
        def kin(y: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.atleast_1d(float(((c - Ai @ np.exp(y[: n - 2])) / c).min()))

        # the linear rows hold for the untilted path only
        cons = [{"type": "ineq", "fun": slosh}]
        if not free:
            cons.insert(0, {"type": "ineq", "fun": kin})
        # each restart from the shortest feasible point so far, radius x 0.3
        x_last = cobyla_restarts(
            lambda y: fun(y)[0],
            y0,
            lambda _y: box,
            cons,
            opts,
            lambda: variables(min(record, key=lambda r: r[0])[1]) if record else None,
            "OCP",
        )
    else:
        res = minimize(
            fun,
            y0,
            jac=True,
            method="SLSQP",
            bounds=[(y_lo, y_hi)] * (n - 2),
            constraints=[
                {
                    "type": "ineq",
                    "fun": lambda y: c - Ai @ np.exp(y),
                    "jac": lambda y: -Ai * np.exp(y)[None, :],
                },
                {"type": "ineq", "fun": slosh, "jac": slosh_jac},
            ],
            options={"maxiter": opts.ocp_iterations, "ftol": 1e-4},
            callback=lambda y: log.debug(
                "SLSQP iterate: %.3f s, sloshing log-margin %.4f",
                fun(y)[0],
                float(slosh(y).min()),
            ),
        )
        log.info("SLSQP: %s (%d evaluations)", res.message, res.nfev)
        x_last = np.asarray(res.x)
    cands = [(best[1].duration, best[0], best[1]), *record]
    try:  # the last iterate, scaled to the feasibility boundary
        last = shortest_scaling(path, evaluate, opts, law_of(x_last), counter)
        cands.append((last[1].duration, last[0], last[1]))
    except LimitError:
        pass
    dur, law, ev = min(cands, key=lambda r: r[0])
    log.info("OCP: %.3f s (warm start %.3f s)", dur, best[1].duration)
    # the boundary along this shape (the SLSQP iterate may sit inside it)
    scaled = shortest_scaling(path, evaluate, opts, law, counter)
    return scaled if scaled[1].duration < dur else (law, ev)
