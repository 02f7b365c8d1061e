"""The fastest motion along a fixed path that keeps every container under its limit.

Problem
-------
A geometric path is given in joint space, ``q(s)`` with a progress ``s`` in [0, 1]
(:class:`DesignPath`, from a joint file or an EE file solved by IK once). A motion is a
rest-to-rest *time law* ``s(t)`` along it; the tray and every container follow the path
exactly, whatever the law. The law is a cascade of FIR stages (the thesis' motion laws,
:func:`sloshlab.trajectory.fir.fir_trajectory`) with stage durations
``T1, r2 T1, r3 T1`` and, as a declared option, the exponential filter of the first
sloshing mode (:mod:`sloshlab.trajectory.shaping`) applied to ``s``. Its taps are
positive with unit sum, so the shaped law stays monotone on [0, 1]: the path is kept.

Constraints, each evaluated on the sampled motion (``dt``, 500 Hz by default):

* joint positions inside the robot's limits;
* joint speeds ``|q'(s) s_dot| <= v_max / speed_factor`` (the thesis' v_max/2 is
  ``speed_factor=2``);
* joint accelerations ``|q''(s) s_dot^2 + q'(s) s_ddot| <= a_max`` (optional);
* every container's predicted peak, over the motion and ``settle`` seconds of rest
  after it, ``<= eta_lim - margin``, for the optimisation model and every check model
  (and, with ``robust``, for every liquid-parameter variant).

Search (scipy only, no home-made solver): for one law shape the feasible-duration
margin is scanned on a geometric grid of durations (one batched model call per grid),
and the first sign change is refined with :func:`scipy.optimize.brentq`. The shape
ratios ``(r2, r3)`` are searched with :func:`scipy.optimize.differential_evolution` on
the resulting shortest duration.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.design.ocp import KnotLaw
from sloshlab.design.shooting import ShootingLaw, SolverReport
from sloshlab.design.spline import SplineLaw
from sloshlab.errors import ConfigError, LimitError
from sloshlab.robots.model import RobotModel
from sloshlab.sloshing.container import Container
from sloshlab.sloshing.predict import MODEL_NAMES
from sloshlab.sloshing.tray import (
    Tray,
    TrayPrediction,
    predict_trays,
    tray_motions_batch,
)

__all__ = [
    "Candidate",
    "DesignOptions",
    "KnotLaw",
    "DesignPath",
    "DesignResult",
    "RobustRanges",
    "evaluate_candidates",
    "optimize_motion",
    "robustness_sweep",
]

#: Progress increments below this (normalised) are repeated samples and dropped.
_S_EPS = 1e-12

log = logging.getLogger(__name__)

#: Law shapes of :class:`DesignOptions`.
#: Widths [s] of the moving averages applied to the rigid-body knot law for the
#: spline law's warm starts (``shape="spline"``).
SPLINE_WARM_SMOOTHING = (0.05, 0.1)

SHAPES = ("optimise", "trapezoidal", "fixed", "freeform", "ocp", "spline")
#: ``ocp_solver="ipopt"``: the warm start's duration over the rigid-body bound.
WARM_FACTOR = 1.25
#: Solvers of ``shape="ocp"``.
OCP_SOLVERS = ("cobyla", "slsqp", "ipopt")


@dataclass(frozen=True, slots=True)
class DesignPath:
    """A geometric joint path ``q(s)``, ``s`` in [0, 1], interpolated by a cubic spline.

    Attributes
    ----------
    s : ndarray, shape (m,)
        Strictly increasing progress, 0 to 1 (normalised cumulative joint distance,
        each joint weighted by ``1 / v_max``).
    q : ndarray, shape (m, 6)
        Joint angles at ``s`` [rad], controller convention.
    robot : RobotModel
    flange2tcp : ndarray, shape (4, 4)
        TCP (tray centre) in the flange frame [m].
    """

    s: NDArray[np.float64]
    q: NDArray[np.float64]
    robot: RobotModel
    flange2tcp: NDArray[np.float64]
    _spline: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        object.__setattr__(self, "_spline", CubicSpline(self.s, self.q, axis=0))

    @classmethod
    def from_joints(
        cls,
        robot: RobotModel,
        q: npt.ArrayLike,
        flange2tcp: npt.ArrayLike,
        *,
        min_step: float = 1e-3,
    ) -> DesignPath:
        """Path through joint samples (rest rows are dropped).

        Samples closer than ``min_step`` times the path length to the previous kept
        one are dropped too (the first and last are kept).

        Raises
        ------
        ConfigError
            Fewer than 4 distinct samples (the path does not move).
        """
        from sloshlab._validation import check_joints

        qa = check_joints(q, name="path joints")
        if qa.ndim != 2:
            msg = f"Expected path joints with shape (n, 6), got {qa.shape}"
            raise ConfigError(msg)
        step = np.linalg.norm(np.diff(qa, axis=0) / robot.velocity_limits, axis=1)
        keep = np.concatenate([[True], step > _S_EPS * max(float(step.sum()), 1e-300)])
        qa = qa[keep]
        length = np.concatenate([[0.0], np.cumsum(step[keep[1:]])])
        if qa.shape[0] < 4 or length[-1] <= 0:
            msg = "the path does not move: fewer than 4 distinct joint samples"
            raise ConfigError(msg)
        # thin samples closer than min_step (of the length): near a rest the recorded
        # steps are ~1e-7 of the length, and the spline through their quantisation
        # noise has q''(s) ~ 1e7 there
        kept = [0]
        for i in range(1, qa.shape[0] - 1):
            if length[i] - length[kept[-1]] >= min_step * length[-1]:
                kept.append(i)
        if (
            len(kept) > 1
            and length[-1] - length[kept[-1]] < 0.5 * min_step * length[-1]
        ):
            kept.pop()
        kept.append(qa.shape[0] - 1)
        if len(kept) >= 4:
            qa, length = qa[kept], length[kept]
        return cls(
            s=length / length[-1],
            q=qa,
            robot=robot,
            flange2tcp=np.asarray(flange2tcp, dtype=np.float64),
        )

    @classmethod
    def from_relative_ee(
        cls,
        robot: RobotModel,
        relative_tcp: npt.ArrayLike,
        q0: npt.ArrayLike,
        flange2tcp: npt.ArrayLike,
        *,
        t: npt.ArrayLike | None = None,
    ) -> DesignPath:
        """Path of a relative EE trajectory (the lab's format), solved by IK from ``q0``.

        Raises
        ------
        IKError
            The path is unreachable, leaves the joint limits or is not continuous.
        """
        from sloshlab.robots.path import solve_relative_tcp_path

        jp = solve_relative_tcp_path(
            robot, relative_tcp, q0, tool=np.asarray(flange2tcp, dtype=np.float64), t=t
        )
        return cls.from_joints(robot, jp.q, flange2tcp)

    def joints(
        self, s: NDArray[np.float64], sd: NDArray[np.float64], sdd: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Joint position, speed and acceleration along a law ``s(t)``.

        Shapes follow ``s`` with a trailing axis of 6 [rad, rad/s, rad/s^2].
        """
        sp = self._spline
        sc = np.clip(s, 0.0, 1.0)
        d1 = sp(sc, 1)
        return (
            sp(sc),
            d1 * sd[..., None],
            sp(sc, 2) * (sd**2)[..., None] + d1 * sdd[..., None],
        )

    def extrapolated(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Joint positions [rad] at progress ``s``, continued past ``[0, 1]``.

        Beyond the ends the end pieces' cubics continue the path, so that a table of
        it keeps its derivatives at ``s = 0`` and ``1`` (where :meth:`joints` clips).
        Shape ``s.shape + (6,)``.
        """
        return np.asarray(self._spline(s), dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Candidate:
    """A rest-to-rest time law along the path.

    Attributes
    ----------
    durations : tuple of float
        FIR stage durations [s] (their sum is the law's duration before the filter).
    filter_omega, filter_zeta : float or None, float
        Exponential filter of a sloshing mode [rad/s, -]; None: no filter.
    steps : tuple of float or None
        Free-form law: relative path progress made in each of K equal parts of the
        first stage (K steps of the reference, each ``durations[0]`` long), i.e. a
        piecewise-constant speed profile smoothed by the other stages. None: one step
        (the FIR law).
    """

    durations: tuple[float, ...]
    filter_omega: float | None = None
    filter_zeta: float = 0.0
    steps: tuple[float, ...] | None = None

    def profile(
        self, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Progress ``s``, ``s_dot`` [1/s] and ``s_ddot`` [1/s^2], shape (n,) each."""
        from sloshlab.trajectory.fir import (
            fir_filter,
            fir_trajectory,
            n_taps_from_durations,
        )

        if self.steps is None:
            der = fir_trajectory(1.0, self.durations, dt=dt).derivatives[:, :, 0]
        else:
            # a staircase of K steps, one per first-stage length: the first stage
            # turns it into a piecewise-constant speed, the others smooth it
            N = n_taps_from_durations(self.durations, dt)
            w = np.asarray(self.steps, dtype=np.float64)
            w = w / w.sum()
            K = w.shape[0]
            ref = np.zeros(K * int(N[0]) + int(N[1:].sum()) + 2)
            for k in range(K):
                ref[1 + k * int(N[0]) :] += w[k]
            ref[-1] = 1.0
            # fir_filter lets the reference enter one sample later than
            # fir_trajectory does; drop that sample so that K = 1 is the FIR law
            der = fir_filter(ref, self.durations, dt=dt)[:, 1:, 0]
        s, sd = der[0], der[1]
        sdd = der[2] if der.shape[0] > 2 else np.zeros_like(s)
        if self.filter_omega is not None:
            from sloshlab.trajectory.shaping import exponential_filter

            x = exponential_filter(
                np.column_stack([s, sd, sdd]), self.filter_omega, self.filter_zeta, dt
            )
            s, sd, sdd = x[:, 0], x[:, 1], x[:, 2]
        return s, sd, sdd

    def duration(self, dt: float) -> float:
        """Duration of the sampled law [s]."""
        return float((self.profile(dt)[0].shape[0] - 1) * dt)


#: A time law of any shape.
Law = Candidate | KnotLaw | SplineLaw | ShootingLaw


@dataclass(frozen=True, slots=True)
class RobustRanges:
    """Declared ranges of the liquid parameters for the robustness sweep.

    Attributes
    ----------
    omega_rel : float
        Relative spread of the mode-1 frequency, ``omega (1 +- omega_rel)``.
    zeta_scale : tuple of 2 float
        Damping ratio multiplied by each of these.
    fill_rel : float
        Relative spread of the fill height (its theoretical omega follows).
    """

    omega_rel: float = 0.05
    zeta_scale: tuple[float, float] = (0.5, 2.0)
    fill_rel: float = 0.05

    def variants(
        self, c: Container, *, full: bool = False
    ) -> list[tuple[str, Container]]:
        """Perturbed liquids: the 6 axis extremes, or with ``full`` the 27-point grid."""
        w0 = c.mode(1).omega
        z0 = c.mode(1).zeta
        ws = (1 - self.omega_rel, 1.0, 1 + self.omega_rel)
        zs = (self.zeta_scale[0], 1.0, self.zeta_scale[1])
        fs = (1 - self.fill_rel, 1.0, 1 + self.fill_rel)
        out: list[tuple[str, Container]] = []
        for fw in ws:
            for fz in zs:
                for ff in fs:
                    n_off = (fw != 1.0) + (fz != 1.0) + (ff != 1.0)
                    if n_off == 0 or (not full and n_off != 1):
                        continue
                    theory = replace(c, omega=None, zeta=None)
                    moved = replace(theory, fill_height=c.fill_height * ff)
                    w = w0 * moved.mode(1).omega / theory.mode(1).omega * fw
                    v = replace(moved, omega=w, zeta=min(z0 * fz, 0.99))
                    out.append((f"omega x{fw:g}, zeta x{fz:g}, fill x{ff:g}", v))
        return out


@dataclass(frozen=True, slots=True)
class DesignOptions:
    """Declared options of :func:`optimize_motion` (SI units).

    Attributes
    ----------
    model : str
        Sloshing model the motion is optimised with.
    check_models : tuple of str
        Further models whose predicted peaks must also respect the limit.
    eta_lim : float
        Limit for containers that have none of their own [m].
    margin : float
        Declared safety margin: peaks must stay ``<= eta_lim - margin`` [m].
    speed_factor : float
        Joint speeds must stay below ``v_max / speed_factor`` (thesis: 2).
    accel_limits : bool
        Enforce the robot's joint acceleration limits (times ``accel_factor``).
    accel_factor : float
        Scale of the acceleration limits.
    shape : {"optimise", "trapezoidal", "fixed", "freeform", "ocp"}
        Law shape: searched ratios, the thesis' trapezoidal law (T/2, T/4, T/4), the
        ``ratios`` given, or ``"freeform"``: the searched ratios, then a
        piecewise-constant speed over ``freeform_bins`` equal parts of the first stage
        (:attr:`Candidate.steps`), refined with Nelder-Mead from the ratio optimum;
        ``"ocp"``: the minimum-time free-form law of :mod:`sloshlab.design.ocp`
        (``s_dot^2`` on ``ocp_knots`` segments, ``ocp_solver``); ``"spline"``: the
        smooth free-form law of :mod:`sloshlab.design.spline` (a quintic B-spline
        of time with ``spline_weights`` free coefficients, COBYLA with the
        ``ocp_iterations``, ``ocp_trust_radius`` and ``ocp_restarts`` budget), for
        tilted motions.
    ratios : tuple of 2 float
        ``(r2, r3)`` for ``shape="fixed"``; stage durations ``T1, r2 T1, r3 T1``.
    ratio_bounds : tuple of 2 float
        Search box of each ratio for ``shape="optimise"``.
    exp_filter : bool
        Apply the exponential filter of the first container's first mode to ``s``.
    robust : RobustRanges or None
        Also constrain the 6 extreme liquid variants of each container.
    settle : float
        Rest appended after the motion for the prediction [s].
    dt : float
        Sample period [s].
    grid_step : float
        Relative step of the duration scan.
    max_iterations, popsize, seed : int
        Budget of the differential evolution (shape search).
    freeform_bins, freeform_evaluations : int
        Number of speed bins and Nelder-Mead budget (objective calls) of the
        free-form refinement.
    ocp_knots, ocp_iterations : int
        ``shape="ocp"`` (:mod:`sloshlab.design.ocp`): number of path segments N of
        the knot law and the solver's budget (see ``ocp_solver``).
    ocp_fd_step : float
        Finite-difference step of the sloshing Jacobian in ``log(s_dot^2)`` at each
        knot.
    ocp_solver : {"cobyla", "slsqp", "ipopt"}
        ``"slsqp"``: SLSQP with the batched finite-difference Jacobian (iteration
        budget ``ocp_iterations``); ``"cobyla"``: derivative-free COBYLA (budget
        ``ocp_iterations`` model calls, initial trust radius ``ocp_trust_radius`` in
        ``log(s_dot^2)``); ``"ipopt"``: not the knot law but the multiple-shooting
        problem of :mod:`sloshlab.design.shooting` (CasADi + IPOPT, the ``design``
        extra): piecewise-constant ``s''`` (and tilt accelerations with
        ``orientation="free"``) on ``ocp_intervals`` intervals, the multimode liquid
        inside the problem, checked by sloshlab after each solve.
    ocp_intervals, ocp_table_s, ocp_tilt_max, ocp_limit_use, ocp_rounds : int, int, float, float, int
        ``ocp_solver="ipopt"``: intervals ``N`` of the law; values of ``s`` of the
        joint table; its tilt range [rad] (and the tilt's bound); the share of
        ``v_max`` and ``a_max`` imposed inside the problem (the check uses the
        whole; 0.97: the quadratic tilt fit of the joints reads q1's acceleration
        2-3 % low on the lab's arc); solves at most (each after tightening what sloshlab's check found
        violated).
    ocp_substeps : int
        ``ocp_solver="ipopt"``: RK4 steps of the liquid per interval (its inputs at
        ``2 ocp_substeps + 1`` points of each interval).
    ipopt_iterations : int
        IPOPT's iteration limit per solve.
    ocp_trust_radius : float
        See ``ocp_solver``.
    ocp_restarts : int
        COBYLA restarts from the shortest feasible point, each with 0.3 times the
        previous trust radius and its own ``ocp_iterations`` budget.
    ocp_warm_fir : bool
        Also warm-start the optimal control from the FIR ratio optimum (its
        differential evolution first); the shorter of the two is returned.
    spline_weights : int
        ``shape="spline"``: number of free coefficient weights of the law.
    tilt : float or None
        Tilt compensation (:mod:`sloshlab.design.tilt`): the tray axis leans toward
        ``a - g`` of the compensation point (the containers' mode-1 pendulum-mass
        centroid, also the rotation centre), the yaw kept; the value is the
        compensation factor in [0, 1] (the fraction of the full tilt angle). None:
        no tilt. The tilted poses are solved by IK per sample (the branch nearest
        the untilted joints, continuity checked), and the joint limits and the
        models see the tilted motion.
    tilt_pivot : {"pendulum", "flange", "wrist"}
        Rotation centre of the tilt: the compensation point itself (exact, S7
        section IV-A; the arm swings the wrist around it), the flange centre, or
        the robot's wrist centre (only the wrist joints tilt). Away from the
        compensation point the containers move off the path by the tilt, and the
        models see that.
    tilt_free : bool
        ``shape="spline"`` with ``tilt``: the compensation factor is one more
        variable of the optimisation, in [0, 1], started from ``tilt``.
    tilt_knots : int
        ``shape="spline"`` with ``tilt``: 0 (default) for a constant factor; ``n
        >= 2`` for a progress-varying factor ``k(s)``, a clamped cubic B-spline of
        the progress with ``n`` coefficients in [0, 1] that are variables of the
        optimisation, started from ``tilt`` (:attr:`SplineLaw.tilt_profile`). The
        reported rigid-body bound with tilt keeps the constant ``tilt``.
    tilt_smoothing : float
        Width of each of the two centred moving averages applied to the
        compensation acceleration [s] (C1 acceleration, continuous orientation and
        bounded wrist acceleration). The tray starts tilting this long before the
        translation and ends as long after it; both count in the duration.
    law_smoothing : float
        Width of each of two moving averages (FIR stages) applied to the time law
        ``s(t)`` itself [s], for any shape; 0: none. They make ``s_ddot`` C1 (a
        knot law's is piecewise constant), so that the tilt that follows the
        acceleration has a bounded angular acceleration; the law gets ``2 *
        law_smoothing`` longer. Their taps are positive, so the law stays on the
        path.
    orientation : {"path", "free"}
        ``"path"`` (default): the tray keeps the path's orientation (or the
        ``tilt`` compensation). ``"free"`` (``shape="ocp"``, no ``tilt``): the tray
        tilts by two angles about its own ``x`` and ``y`` axes, each a clamped cubic
        B-spline of the progress with ``orientation_knots`` free interior
        coefficients and zero ends (:mod:`sloshlab.design.orientation`); the
        coefficients are variables of the optimal control together with the law,
        and the reported rigid-body bound with tilt is the same search without the
        sloshing constraint.
    orientation_knots : int
        Free coefficients per axis of the free orientation (>= 1).
    orientation_pivot : {"pendulum", "tcp", "flange", "wrist"}
        Rotation centre of the free orientation: the containers' mode-1 mass
        centroid (:func:`sloshlab.design.tilt.compensation_point`), the tray centre
        (TCP), the flange centre or the wrist centre.
    orientation_bound : float
        Largest magnitude of an orientation coefficient [rad] (the angles stay
        within it: a B-spline stays in its coefficients' hull).
    orientation_warm_tilt : float or None
        With the free orientation (ignored without): also warm-start from the
        ``shape="spline"`` optimum with this compensation factor
        (:mod:`sloshlab.design.tilt`, ``tilt_smoothing``), its law as a knot law
        and its tilt projected on the orientation splines (costs that
        optimisation first). None: not.
    """

    model: str = "NL2"
    check_models: tuple[str, ...] = ("multimode",)
    eta_lim: float = 0.015
    margin: float = 0.0005
    speed_factor: float = 1.0
    accel_limits: bool = True
    accel_factor: float = 1.0
    shape: str = "optimise"
    ratios: tuple[float, float] = (0.5, 0.5)
    ratio_bounds: tuple[float, float] = (0.05, 1.0)
    exp_filter: bool = False
    robust: RobustRanges | None = None
    settle: float = 1.5
    dt: float = 0.002
    grid_step: float = 0.06
    max_iterations: int = 4
    popsize: int = 4
    freeform_bins: int = 6
    freeform_evaluations: int = 120
    seed: int = 0
    ocp_knots: int = 20
    ocp_iterations: int = 250
    ocp_fd_step: float = 1e-4
    ocp_warm_fir: bool = False
    ocp_solver: str = "cobyla"
    ocp_trust_radius: float = 0.1
    ocp_restarts: int = 1
    ocp_intervals: int = 60
    ocp_table_s: int = 200
    ocp_tilt_max: float = 0.35
    ocp_limit_use: float = 0.97
    ocp_rounds: int = 3
    ocp_substeps: int = 2
    ipopt_iterations: int = 400
    tilt: float | None = None
    tilt_smoothing: float = 0.05
    law_smoothing: float = 0.0
    tilt_free: bool = False
    tilt_pivot: str = "pendulum"
    spline_weights: int = 10
    tilt_knots: int = 0
    orientation: str = "path"
    orientation_knots: int = 4
    orientation_pivot: str = "pendulum"
    orientation_bound: float = 0.5
    orientation_warm_tilt: float | None = None

    def __post_init__(self) -> None:
        for m in (self.model, *self.check_models):
            if m not in MODEL_NAMES:
                msg = f"unknown sloshing model {m!r}; choose one of: {', '.join(MODEL_NAMES)}"
                raise ConfigError(msg)
        checks = (
            ("eta_lim", self.eta_lim, 0.0),
            ("dt", self.dt, 0.0),
            ("grid_step", self.grid_step, 0.0),
        )
        for name, v, lo in checks:
            if not (math.isfinite(v) and v > lo):
                msg = f"{name} must be a positive finite number, got {v!r}"
                raise ConfigError(msg)
        if not (math.isfinite(self.margin) and 0 <= self.margin < self.eta_lim):
            msg = f"margin must be in [0, eta_lim) = [0, {self.eta_lim}) m, got {self.margin!r}"
            raise ConfigError(msg)
        if not (math.isfinite(self.speed_factor) and self.speed_factor >= 1.0):
            msg = f"speed_factor must be >= 1, got {self.speed_factor!r}"
            raise ConfigError(msg)
        if not (math.isfinite(self.accel_factor) and self.accel_factor > 0):
            msg = f"accel_factor must be > 0, got {self.accel_factor!r}"
            raise ConfigError(msg)
        if self.shape not in SHAPES:
            msg = f"shape must be one of {', '.join(SHAPES)}, got {self.shape!r}"
            raise ConfigError(msg)
        if self.spline_weights < 2:
            msg = f"spline_weights must be >= 2, got {self.spline_weights!r}"
            raise ConfigError(msg)
        lo, hi = self.ratio_bounds
        if not (0 < lo < hi):
            msg = f"ratio_bounds must satisfy 0 < lo < hi, got {self.ratio_bounds!r}"
            raise ConfigError(msg)
        if not all(math.isfinite(r) and r > 0 for r in self.ratios):
            msg = f"ratios must be positive, got {self.ratios!r}"
            raise ConfigError(msg)
        if not (self.ocp_knots >= 4 and self.ocp_iterations >= 1):
            msg = "ocp_knots must be >= 4 and ocp_iterations >= 1"
            raise ConfigError(msg)
        if self.ocp_restarts < 0:
            msg = f"ocp_restarts must be >= 0, got {self.ocp_restarts!r}"
            raise ConfigError(msg)
        if self.ocp_solver not in OCP_SOLVERS:
            msg = (
                f"ocp_solver must be one of {', '.join(OCP_SOLVERS)}, got "
                f"{self.ocp_solver!r}"
            )
            raise ConfigError(msg)
        self._check_shooting()
        if not (math.isfinite(self.ocp_trust_radius) and self.ocp_trust_radius > 0):
            msg = f"ocp_trust_radius must be > 0, got {self.ocp_trust_radius!r}"
            raise ConfigError(msg)
        if not (math.isfinite(self.ocp_fd_step) and 0 < self.ocp_fd_step < 1):
            msg = f"ocp_fd_step must be in (0, 1), got {self.ocp_fd_step!r}"
            raise ConfigError(msg)
        if not (self.freeform_bins >= 1 and self.freeform_evaluations >= 1):
            msg = "freeform_bins and freeform_evaluations must be >= 1"
            raise ConfigError(msg)
        if not (math.isfinite(self.settle) and self.settle >= 0):
            msg = f"settle must be >= 0 s, got {self.settle!r}"
            raise ConfigError(msg)
        if self.tilt is not None and not (
            math.isfinite(self.tilt) and 0.0 <= self.tilt <= 1.0
        ):
            msg = f"tilt (compensation factor) must be in [0, 1], got {self.tilt!r}"
            raise ConfigError(msg)
        if not (math.isfinite(self.tilt_smoothing) and self.tilt_smoothing >= 0):
            msg = f"tilt_smoothing must be >= 0 s, got {self.tilt_smoothing!r}"
            raise ConfigError(msg)
        if self.tilt_pivot not in ("pendulum", "flange", "wrist"):
            msg = (
                "tilt_pivot must be 'pendulum', 'flange' or 'wrist', got "
                f"{self.tilt_pivot!r}"
            )
            raise ConfigError(msg)
        if self.tilt_knots and (
            self.tilt is None
            or self.shape != "spline"
            or self.tilt_free
            or self.tilt_knots < 2
        ):
            msg = (
                "tilt_knots needs >= 2 knots, a tilt (its start factor), "
                f"shape='spline' and no tilt_free, got {self.tilt_knots!r}"
            )
            raise ConfigError(msg)
        if self.tilt_free and (self.tilt is None or self.shape != "spline"):
            msg = "tilt_free needs a tilt (its start factor) and shape='spline'"
            raise ConfigError(msg)
        self._check_orientation()
        if not (math.isfinite(self.law_smoothing) and self.law_smoothing >= 0):
            msg = f"law_smoothing must be >= 0 s, got {self.law_smoothing!r}"
            raise ConfigError(msg)

    def _check_orientation(self) -> None:
        from sloshlab.design.orientation import PIVOTS

        if self.orientation not in ("path", "free"):
            msg = f"orientation must be 'path' or 'free', got {self.orientation!r}"
            raise ConfigError(msg)
        if self.orientation_pivot not in PIVOTS:
            msg = (
                f"orientation_pivot must be one of {', '.join(PIVOTS)}, got "
                f"{self.orientation_pivot!r}"
            )
            raise ConfigError(msg)
        if self.orientation_knots < 1:
            msg = f"orientation_knots must be >= 1, got {self.orientation_knots!r}"
            raise ConfigError(msg)
        w = self.orientation_warm_tilt
        if w is not None and not (math.isfinite(w) and 0.0 <= w <= 1.0):
            msg = f"orientation_warm_tilt must be a factor in [0, 1], got {w!r}"
            raise ConfigError(msg)
        if not (math.isfinite(self.orientation_bound) and self.orientation_bound > 0):
            msg = f"orientation_bound must be > 0 rad, got {self.orientation_bound!r}"
            raise ConfigError(msg)
        if self.orientation == "free" and (
            self.shape != "ocp"
            or self.tilt is not None
            or self.ocp_solver not in ("cobyla", "ipopt")
        ):
            msg = (
                "orientation='free' needs shape='ocp', the COBYLA or IPOPT solver "
                "and no tilt compensation"
            )
            raise ConfigError(msg)

    def _check_shooting(self) -> None:
        ints = (
            ("ocp_intervals", self.ocp_intervals, 4),
            ("ocp_table_s", self.ocp_table_s, 8),
            ("ocp_rounds", self.ocp_rounds, 1),
            ("ocp_substeps", self.ocp_substeps, 1),
            ("ipopt_iterations", self.ipopt_iterations, 1),
        )
        for name, v, lo in ints:
            if not (isinstance(v, int) and v >= lo):
                msg = f"{name} must be an integer >= {lo}, got {v!r}"
                raise ConfigError(msg)
        if not (math.isfinite(self.ocp_tilt_max) and 0 < self.ocp_tilt_max <= 0.6):
            msg = f"ocp_tilt_max must be in (0, 0.6] rad, got {self.ocp_tilt_max!r}"
            raise ConfigError(msg)
        if not (math.isfinite(self.ocp_limit_use) and 0 < self.ocp_limit_use <= 1):
            msg = f"ocp_limit_use must be in (0, 1], got {self.ocp_limit_use!r}"
            raise ConfigError(msg)
        if self.ocp_solver == "ipopt" and (
            self.shape != "ocp" or self.tilt is not None or self.law_smoothing
        ):
            msg = (
                "ocp_solver='ipopt' needs shape='ocp' and no tilt compensation or law "
                "smoothing (its law is its own: orientation='free' frees the tilt)"
            )
            raise ConfigError(msg)

    @property
    def models(self) -> tuple[str, ...]:
        """Every model in the constraint, optimisation model first."""
        return tuple(dict.fromkeys((self.model, *self.check_models)))


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Constraint values of one candidate (see :func:`evaluate_candidates`).

    Attributes
    ----------
    duration : float
        Duration of the motion [s].
    speed_ratio, accel_ratio : float
        Largest joint speed / allowed speed and acceleration / allowed acceleration.
    position_ok : bool
        Every joint inside its position limits.
    peaks : dict of str to ndarray, shape (n_variants, n_containers)
        Predicted peak of each container [m] per model; row 0 is the nominal liquid.
    margin : float
        Feasibility margin (>= 0: feasible): the smaller of the kinematic margin
        ``1 - max(ratios)`` and the sloshing margin ``min (lim - margin - peak) / lim``.
    """

    duration: float
    speed_ratio: float
    accel_ratio: float
    position_ok: bool
    peaks: dict[str, NDArray[np.float64]]
    margin: float

    @property
    def feasible(self) -> bool:
        """All constraints hold."""
        return self.margin >= 0.0


def _limits(tray: Tray, opts: DesignOptions) -> NDArray[np.float64]:
    return np.array(
        [opts.eta_lim if c.eta_lim is None else c.eta_lim for c in tray.containers]
    )


def _variant_sets(tray: Tray, opts: DesignOptions) -> list[list[Container]]:
    nominal = [c.container for c in tray.containers]
    sets = [nominal]
    if opts.robust is not None:
        per = [opts.robust.variants(c) for c in nominal]
        for k in range(len(per[0])):
            sets.append([per[i][k][1] for i in range(len(nominal))])
    return sets


def _kinematics(
    path: DesignPath,
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    qdd: NDArray[np.float64],
    opts: DesignOptions,
) -> tuple[float, float, bool]:
    robot = path.robot
    vr = float((np.abs(qd) / (robot.velocity_limits / opts.speed_factor)).max())
    ar = 0.0
    if opts.accel_limits and robot.acceleration_limits is not None:
        ar = float(
            (np.abs(qdd) / (robot.acceleration_limits * opts.accel_factor)).max()
        )
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    pos_ok = bool(((q >= lo) & (q <= hi)).all())
    return vr, ar, pos_ok


def _smoothed_law(
    prof: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    dt: float,
    width: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Two causal moving averages of ``width`` seconds applied to a law and its rates.

    Convolution commutes with differentiation, so the rates of the smoothed law are
    the smoothed rates. The law gets ``2 (w - 1)`` samples longer (``w`` the width in
    samples) and ends at rest at s = 1.
    """
    if width <= 0:
        return prof
    w = max(int(round(width / dt)), 1)
    box = np.full(w, 1.0 / w)
    out = []
    for x, fill in zip(prof, (1.0, 0.0, 0.0), strict=True):
        y = x
        for _ in range(2):
            y = np.convolve(np.concatenate([y, np.full(w - 1, fill)]), box)[
                : y.shape[0] + w - 1
            ]
        out.append(np.asarray(y, dtype=np.float64))
    out[0][-1] = 1.0
    out[1][-1] = 0.0
    out[2][-1] = 0.0
    return out[0], out[1], out[2]


def _padded(
    cands: Sequence[Law],
    dt: float,
    settle: float,
    *,
    lead: int = 0,
    law_smoothing: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], list[int]]:
    """Laws on one grid: ``lead`` rest samples at s = 0, the law, then rest at s = 1.

    The returned lengths count ``lead`` samples before and after each law (the tilt's
    lead and tail, see :mod:`sloshlab.design.tilt`).
    """
    profs = [_smoothed_law(c.profile(dt), dt, law_smoothing) for c in cands]
    lengths = [p[0].shape[0] + 2 * lead for p in profs]
    n = max(p[0].shape[0] for p in profs) + lead + max(int(round(settle / dt)), lead)
    S = np.ones((len(cands), n))
    SD = np.zeros((len(cands), n))
    SDD = np.zeros((len(cands), n))
    S[:, :lead] = 0.0
    for i, (s, sd, sdd) in enumerate(profs):
        S[i, lead : lead + s.shape[0]] = s
        SD[i, lead : lead + s.shape[0]] = sd
        SDD[i, lead : lead + s.shape[0]] = sdd
    return S, SD, SDD, lengths


@dataclass(frozen=True, slots=True)
class _Realised:
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    tcp2world: NDArray[np.float64]
    lengths: list[int]
    ik_ok: list[bool]
    tilt: NDArray[np.float64] | None = None


def _realise(
    path: DesignPath,
    cands: Sequence[Law],
    opts: DesignOptions,
    *,
    settle: float,
    tray: Tray | None = None,
) -> _Realised:
    """Sample the candidates (padded at rest to one grid) into joints and tray poses.

    With ``opts.tilt`` (``tray`` then required: its compensation point) the tray
    poses are tilt-compensated, the joints solved by IK, and their speeds and
    accelerations are central finite differences of the sampled joints.
    """
    dt = opts.dt
    lead = 0
    if opts.tilt is not None:
        from sloshlab.design.tilt import smoothing_samples

        lead = smoothing_samples(opts.tilt_smoothing, dt) if opts.tilt_smoothing else 1
    S, SD, SDD, lengths = _padded(
        cands, dt, settle, lead=lead, law_smoothing=opts.law_smoothing
    )
    q, qd, qdd = path.joints(S, SD, SDD)
    t = np.asarray(np.arange(S.shape[1]) * dt, dtype=np.float64)
    T = path.robot.fk(q) @ path.flange2tcp
    ok = [True] * len(cands)
    if opts.orientation == "free":
        return _oriented(path, cands, opts, t, S, q, T, lengths, tray)
    if opts.tilt is None:
        return _Realised(t, q, qd, qdd, T, lengths, ok)
    from sloshlab.design.tilt import compensation_point, tilted_joints, tilted_poses

    if tray is None:
        msg = "tilt compensation needs the tray (its compensation point)"
        raise ConfigError(msg)
    factors = np.array(
        [
            [k if (k := getattr(c, "tilt_factor", None)) is not None else opts.tilt]
            for c in cands
        ],
        dtype=np.float64,
    )
    if any(getattr(c, "tilt_profile", None) is not None for c in cands):
        # progress-varying factor k(s) per sample (the law's tilt_profile)
        factors = np.array(
            [
                c.tilt_factors(S[i])  # type: ignore[union-attr]
                if getattr(c, "tilt_profile", None) is not None
                else np.full(S.shape[1], factors[i, 0])
                for i, c in enumerate(cands)
            ],
            dtype=np.float64,
        )
    pivot = (
        _arm_pivot(path, opts.tilt_pivot)
        if opts.tilt_pivot in ("wrist", "flange")
        else None
    )
    Tt, angle, up_ok = tilted_poses(
        T, dt, compensation_point(tray), factors, opts.tilt_smoothing, pivot=pivot
    )
    qt, oks = tilted_joints(path.robot, path.flange2tcp, Tt, q, dt)
    oks = oks & up_ok
    qd = np.gradient(qt, dt, axis=1)
    qdd = np.zeros_like(qt)
    qdd[:, 1:-1] = (qt[:, 2:] - 2.0 * qt[:, 1:-1] + qt[:, :-2]) / (dt * dt)
    T = path.robot.fk(qt) @ path.flange2tcp
    return _Realised(
        t, qt, qd, qdd, T, lengths, [bool(x) for x in oks], np.asarray(angle)
    )


def _arm_pivot(path: DesignPath, which: str) -> NDArray[np.float64]:
    """Return the flange or the wrist centre in the tray (TCP) frame [m]."""
    from sloshlab.frames import invert_transforms

    depth = path.robot.opw.c4 if which == "wrist" else 0.0
    wc = np.array([0.0, 0.0, -depth, 1.0])  # in the flange frame
    return np.asarray((invert_transforms(path.flange2tcp) @ wc)[:3], dtype=np.float64)


def _orientation_pivot(
    path: DesignPath, tray: Tray | None, opts: DesignOptions
) -> NDArray[np.float64]:
    """Return the free orientation's rotation centre in the tray frame [m]."""
    from sloshlab.design.tilt import compensation_point

    if opts.orientation_pivot == "pendulum":
        if tray is None:
            msg = "the pendulum pivot of the free orientation needs the tray"
            raise ConfigError(msg)
        return compensation_point(tray)
    if opts.orientation_pivot == "tcp":
        return np.zeros(3)
    return _arm_pivot(path, opts.orientation_pivot)


def _oriented(
    path: DesignPath,
    cands: Sequence[Law],
    opts: DesignOptions,
    t: NDArray[np.float64],
    S: NDArray[np.float64],
    q: NDArray[np.float64],
    T: NDArray[np.float64],
    lengths: list[int],
    tray: Tray | None,
) -> _Realised:
    """Turn sampled candidates by their free orientation (``orientation="free"``).

    Each candidate's ``orientation`` coefficients (none: zero tilt) turn the tray
    about the declared pivot; the joints are solved by IK per sample and their rates
    are central finite differences.
    """
    from sloshlab.design.orientation import orientation_angles, oriented_poses
    from sloshlab.design.tilt import tilted_joints

    dt = opts.dt
    angles = np.zeros((*S.shape, 2))
    for i, c in enumerate(cands):
        if (co := getattr(c, "orientation", None)) is not None:
            angles[i] = orientation_angles(co, S[i])
        elif isinstance(c, ShootingLaw) and (a := c.angles(dt)) is not None:
            # a function of time: the law's own samples, then upright at rest
            angles[i, : a.shape[0]] = a
    pivot = _orientation_pivot(path, tray, opts)
    # where no candidate is turned (the rest after the laws) the joints are the
    # nominal ones: IK and FK only up to the last turned sample
    turned = np.flatnonzero(np.abs(angles).max(axis=(0, 2)) > 0.0)
    if turned.size == 0:
        qd = np.gradient(q, dt, axis=1)
        qdd = np.zeros_like(q)
        qdd[:, 1:-1] = (q[:, 2:] - 2.0 * q[:, 1:-1] + q[:, :-2]) / (dt * dt)
        return _Realised(
            t, q, qd, qdd, T, lengths, [True] * len(cands), np.zeros(S.shape)
        )
    m = min(int(turned[-1]) + 2, S.shape[1])
    Tt, tilt = oriented_poses(T[:, :m], angles[:, :m], pivot)
    qm, oks = tilted_joints(path.robot, path.flange2tcp, Tt, q[:, :m], dt)
    qt = q.copy()
    qt[:, :m] = qm
    qd = np.gradient(qt, dt, axis=1)
    qdd = np.zeros_like(qt)
    qdd[:, 1:-1] = (qt[:, 2:] - 2.0 * qt[:, 1:-1] + qt[:, :-2]) / (dt * dt)
    T = T.copy()
    T[:, :m] = path.robot.fk(qm) @ path.flange2tcp
    full = np.zeros(S.shape)
    full[:, :m] = tilt
    return _Realised(t, qt, qd, qdd, T, lengths, [bool(x) for x in oks], full)


def evaluate_candidates(
    path: DesignPath,
    tray: Tray,
    cands: Sequence[Law],
    opts: DesignOptions,
    *,
    sloshing: bool = True,
) -> list[Evaluation]:
    """Evaluate the constraints of many candidate laws (one batched model call each).

    Parameters
    ----------
    path : DesignPath
    tray : Tray
    cands : sequence of Candidate
    opts : DesignOptions
    sloshing : bool, optional
        False: kinematic constraints only (no model call).

    Returns
    -------
    list of Evaluation
    """
    dt = opts.dt
    mo = _realise(path, cands, opts, settle=opts.settle if sloshing else 0.0, tray=tray)
    lengths = mo.lengths
    kin = [
        _kinematics(path, mo.q[i], mo.qd[i], mo.qdd[i], opts)
        if mo.ik_ok[i]
        else (9.9, 9.9, False)
        for i in range(len(cands))
    ]
    lim = _limits(tray, opts)
    peaks: list[dict[str, NDArray[np.float64]]] = [{} for _ in cands]
    if sloshing:
        motion_sets = tray_motions_batch(mo.t, mo.tcp2world, tray)
        for model in opts.models:
            rows: list[list[NDArray[np.float64]]] = [[] for _ in cands]
            for cs in _variant_sets(tray, opts):
                preds = predict_trays(
                    motion_sets, tray, model, containers=cs, ignore_errors=True
                )
                for i, p in enumerate(preds):
                    rows[i].append(p.peaks)
            for i in range(len(cands)):
                peaks[i][model] = np.stack(rows[i])
    out = []
    for i, (vr, ar, pos_ok) in enumerate(kin):
        m_kin = 1.0 - max(vr, ar) if pos_ok else -1.0
        m_slosh = math.inf
        for pk in peaks[i].values():
            with np.errstate(invalid="ignore"):
                rel = (lim - opts.margin - pk) / lim
            m_slosh = min(
                m_slosh, float(np.nanmin(rel)) if np.isfinite(rel).all() else -1.0
            )
        out.append(
            Evaluation(
                duration=(lengths[i] - 1) * dt,
                speed_ratio=vr,
                accel_ratio=ar,
                position_ok=pos_ok,
                peaks=peaks[i],
                margin=min(m_kin, m_slosh),
            )
        )
    return out


class _Counter:
    def __init__(self) -> None:
        self.n = 0


def _candidate(
    total: float,
    ratios: tuple[float, float],
    filt: tuple[float | None, float],
    stages: int = 3,
    steps: tuple[float, ...] | None = None,
) -> Candidate:
    r2, r3 = ratios
    if steps is not None:
        t1 = total / (1.0 + r2 + r3)
        k = len(steps)
        return Candidate((t1 / k, r2 * t1, r3 * t1), filt[0], filt[1], steps)
    if stages == 4:
        t1 = total / (1.0 + r2 + 2 * r3)
        return Candidate((t1, r2 * t1, r3 * t1, r3 * t1), filt[0], filt[1])
    t1 = total / (1.0 + r2 + r3)
    return Candidate((t1, r2 * t1, r3 * t1), filt[0], filt[1])


def _shortest(
    path: DesignPath,
    tray: Tray,
    opts: DesignOptions,
    ratios: tuple[float, float],
    filt: tuple[float | None, float],
    counter: _Counter,
    *,
    sloshing: bool = True,
    steps: tuple[float, ...] | None = None,
) -> tuple[Candidate, Evaluation]:
    """Shortest feasible FIR total duration for one law shape (grid scan + brentq)."""
    from scipy.optimize import brentq

    dt = opts.dt
    st = 3
    unit = evaluate_candidates(
        path, tray, [_candidate(1.0, ratios, filt, st, steps)], opts, sloshing=False
    )[0]
    counter.n += 1
    # speeds scale as 1/T and accelerations as 1/T^2 for the unfiltered law
    d_kin = max(unit.speed_ratio, math.sqrt(unit.accel_ratio), 4 * dt * 3)
    lo = 0.97 * d_kin
    n_grid = 8
    prev: tuple[float, Evaluation] | None = None
    for _block in range(6):
        totals = [lo * (1 + opts.grid_step) ** k for k in range(n_grid)]
        evs = evaluate_candidates(
            path,
            tray,
            [_candidate(x, ratios, filt, st, steps) for x in totals],
            opts,
            sloshing=sloshing,
        )
        counter.n += len(totals)
        for x, ev in zip(totals, evs, strict=True):
            if ev.feasible:
                if prev is None:
                    return _candidate(x, ratios, filt, st, steps), ev
                a, ev_a = prev

                def h(total: float) -> float:
                    counter.n += 1
                    e = evaluate_candidates(
                        path,
                        tray,
                        [_candidate(total, ratios, filt, st, steps)],
                        opts,
                        sloshing=sloshing,
                    )[0]
                    return e.margin

                try:
                    root = float(brentq(h, a, x, xtol=2 * dt, maxiter=30))
                except ValueError:
                    root = x
                best = (x, ev)
                for y in (root, root + dt):
                    if a < y < x:
                        e = evaluate_candidates(
                            path,
                            tray,
                            [_candidate(y, ratios, filt, st, steps)],
                            opts,
                            sloshing=sloshing,
                        )[0]
                        counter.n += 1
                        if e.feasible:
                            best = (y, e)
                            break
                return _candidate(best[0], ratios, filt, st, steps), best[1]
            prev = (x, ev)
        lo = totals[-1] * (1 + opts.grid_step)
    msg = (
        f"no feasible motion up to {lo:.2f} s along this path: the sloshing limit "
        f"({opts.eta_lim * 1e3:.1f} mm - margin) or the joint limits cannot be met; "
        f"last candidate: margin {prev[1].margin if prev else float('nan'):.3f}"
    )
    raise LimitError(msg)


def _freeform(
    path: DesignPath,
    tray: Tray,
    opts: DesignOptions,
    start: tuple[Candidate, Evaluation],
    filt: tuple[float | None, float],
    counter: _Counter,
) -> tuple[Candidate, Evaluation]:
    """Refine a ratio optimum with K free speed bins (scipy Nelder-Mead)."""
    from scipy.optimize import minimize

    d = start[0].durations
    r0 = np.array([d[1] / d[0], d[2] / d[0]])
    K = opts.freeform_bins
    lo, hi = opts.ratio_bounds
    best = [start]

    def objective(x: NDArray[np.float64]) -> float:
        r2, r3 = (float(v) for v in np.clip(x[:2], lo, hi))
        w = tuple(float(v) for v in np.exp(np.clip(x[2:], -3.0, 3.0)))
        try:
            ce = _shortest(path, tray, opts, (r2, r3), filt, counter, steps=w)
        except LimitError:
            return 1e6
        if ce[1].duration < best[0][1].duration:
            best[0] = ce
        return ce[1].duration

    x0 = np.concatenate([r0, np.zeros(K)])
    simplex = np.tile(x0, (x0.size + 1, 1))
    for i in range(x0.size):
        simplex[i + 1, i] += 0.1 * r0[i] if i < 2 else 0.6
    minimize(
        objective,
        x0,
        method="Nelder-Mead",
        options={
            "maxfev": opts.freeform_evaluations,
            "initial_simplex": simplex,
            "xatol": 1e-3,
            "fatol": opts.dt,
        },
    )
    return best[0]


@dataclass(frozen=True, slots=True)
class DesignResult:
    """The optimised motion and what it was compared with.

    Attributes
    ----------
    candidate : Candidate
        The time law.
    evaluation : Evaluation
        Its constraint values.
    t : ndarray, shape (n,)
        Time of the motion [s] (0 to ``duration``).
    q, qd, qdd : ndarray, shape (n, 6)
        Joint trajectory [rad, rad/s, rad/s^2].
    tcp2world : ndarray, shape (n, 4, 4)
        Tray (TCP) poses in the robot base frame.
    predictions : dict of str to TrayPrediction
        Nominal prediction of every constraint model, over the motion and ``settle``.
    eta_lim : ndarray, shape (n_containers,)
        Limit per container [m].
    baseline : tuple of (Candidate, Evaluation) or None
        The unshaped thesis law (trapezoidal, no filter) at its shortest feasible
        duration, when requested.
    kinematic_bound : float
        Shortest duration within the law family from the joint limits alone [s]
        (for ``shape="ocp"`` the rigid-body bound).
    n_evaluations : int
        Candidate evaluations spent.
    wall_time : float
        Seconds spent.
    options : DesignOptions
    rigid_body_bound : float or None
        Time-optimal free-form law under the joint limits alone [s]
        (:func:`sloshlab.design.ocp.rigid_body_bound`), for ``shape="ocp"``,
        without tilt.
    rigid_body_bound_tilt : float or None
        With ``options.tilt``: the shortest scaling of that law whose tilted motion
        respects the joint limits [s] (the tilt's lead and tail included), for
        ``shape="ocp"``. An upper estimate of the bound with tilt (the law's shape is
        the untilted optimum's). With ``options.orientation == "free"``: the
        shortest knot law with the orientation free under the joint limits alone
        (the same COBYLA search as the optimum, no sloshing constraint; a local
        search, so an upper estimate of that bound).
    tilt_angle : ndarray, shape (n,) or None
        Tilt of the tray from the untilted pose [rad], with ``options.tilt`` or the
        free orientation.
    solver : SolverReport or None
        ``ocp_solver="ipopt"``: what IPOPT did, round by round.
    """

    candidate: Law
    evaluation: Evaluation
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    tcp2world: NDArray[np.float64]
    predictions: dict[str, TrayPrediction]
    eta_lim: NDArray[np.float64]
    baseline: tuple[Candidate, Evaluation] | None
    kinematic_bound: float
    n_evaluations: int
    wall_time: float
    options: DesignOptions
    rigid_body_bound: float | None = None
    rigid_body_bound_tilt: float | None = None
    tilt_angle: NDArray[np.float64] | None = None
    solver: SolverReport | None = None

    @property
    def duration(self) -> float:
        """Duration of the motion [s]."""
        return float(self.t[-1] - self.t[0])


def _filter_of(tray: Tray, opts: DesignOptions) -> tuple[float | None, float]:
    if not opts.exp_filter:
        return None, 0.0
    m = tray.containers[0].container.mode(1)
    return m.omega, m.zeta


def _compensated_warm_start(
    path: DesignPath,
    tray: Tray,
    opts: DesignOptions,
    knots: NDArray[np.float64],
    counter: _Counter,
) -> KnotLaw:
    """Warm start of the free orientation from the compensation-tilt spline optimum.

    The ``shape="spline"`` optimum with ``tilt=opts.orientation_warm_tilt``: its
    law through the knots (:func:`sloshlab.design.ocp.knot_law_from_profile`), and
    its tilt (the tilted against the untilted tray poses of the same samples)
    projected on the orientation splines.
    """
    from sloshlab.design.ocp import knot_law_from_profile
    from sloshlab.design.orientation import orientation_fit
    from sloshlab.design.tilt import smoothing_samples

    sp = replace(
        opts,
        shape="spline",
        orientation="path",
        orientation_warm_tilt=None,
        tilt=opts.orientation_warm_tilt,
    )
    r = optimize_motion(path, tray, sp, baseline=False)
    counter.n += r.n_evaluations
    dt = opts.dt
    lead = smoothing_samples(sp.tilt_smoothing, dt) if sp.tilt_smoothing else 1
    S, SD, SDD, _ = _padded([r.candidate], dt, 0.0, lead=lead)
    q, _qd, _qdd = path.joints(S, SD, SDD)
    nominal = path.robot.fk(q[0]) @ path.flange2tcp
    tilted = _realise(path, [r.candidate], sp, settle=0.0, tray=tray).tcp2world[0]
    ob = opts.orientation_bound
    co = np.clip(
        orientation_fit(S[0], nominal, tilted, opts.orientation_knots), -ob, ob
    )
    s, sd, _ = r.candidate.profile(dt)
    law = knot_law_from_profile(s, sd, knots)
    log.info("free orientation: compensation warm start from %.3f s", r.duration)
    return KnotLaw(law.knots, law.b, tuple(float(x) for x in co))


def optimize_motion(
    path: DesignPath,
    tray: Tray,
    opts: DesignOptions | None = None,
    *,
    baseline: bool = True,
) -> DesignResult:
    """Find the fastest law along ``path`` that keeps every container under its limit.

    Parameters
    ----------
    path : DesignPath
        Geometric path of the tray.
    tray : Tray
        Containers (positions, liquids, per-container limits).
    opts : DesignOptions, optional
        Declared options (model, limits, margin, law shape, filter, robustness).
    baseline : bool, optional
        Also find the shortest feasible unshaped thesis law (trapezoidal, no filter).

    Returns
    -------
    DesignResult

    Raises
    ------
    LimitError
        No feasible motion exists within the scanned durations.
    """
    from scipy.optimize import differential_evolution

    opts = opts or DesignOptions()
    t0 = time.perf_counter()
    counter = _Counter()
    filt = _filter_of(tray, opts)
    best: tuple[Law, Evaluation]
    rigid: float | None = None
    rigid_tilt: float | None = None
    thesis: tuple[Candidate, Evaluation] | None = None
    solver: SolverReport | None = None
    if opts.shape == "ocp" and opts.ocp_solver == "ipopt":
        best, rigid, rigid_tilt, thesis, solver = _shooting(path, tray, opts, counter)
    elif opts.shape == "ocp":
        from sloshlab.design.ocp import knot_law_from_profile, ocp_optimize
        from sloshlab.design.ocp import rigid_body_bound as _rigid

        bound_law = _rigid(path, opts, n_knots=opts.ocp_knots)
        rigid = bound_law.duration(opts.dt)
        if opts.tilt is not None:
            from sloshlab.design.ocp import shortest_scaling

            def evaluate_kin(laws: Sequence[KnotLaw]) -> list[Evaluation]:
                return evaluate_candidates(path, tray, laws, opts, sloshing=False)

            rigid_tilt = shortest_scaling(path, evaluate_kin, opts, bound_law, counter)[
                1
            ].duration
        free_bound: KnotLaw | None = None
        if opts.orientation == "free":
            # the rigid-body bound with the orientation free: the same search,
            # joint limits alone
            def evaluate_kin_o(laws: Sequence[KnotLaw]) -> list[Evaluation]:
                return evaluate_candidates(path, tray, laws, opts, sloshing=False)

            free_bound = ocp_optimize(
                path, tray, evaluate_kin_o, opts, [bound_law], bound_law, counter
            )[0]
            rigid_tilt = free_bound.duration(opts.dt)
        # warm starts: the rigid-body law and the thesis' FIR law (both scaled)
        # (the untilted one: it is the unshaped baseline too, and its unit-time
        # kinematic probe would break IK continuity)
        thesis = _shortest(
            path,
            tray,
            replace(opts, orientation="path"),
            (0.5, 0.5),
            (None, 0.0),
            counter,
        )
        s, sd, _ = thesis[0].profile(opts.dt)
        knots = np.asarray(bound_law.knots)
        warm = [bound_law, knot_law_from_profile(s, sd, knots)]
        fir: tuple[Law, Evaluation] | None = None
        if opts.ocp_warm_fir:
            # and the FIR ratio optimum (differential evolution)
            r = optimize_motion(
                path,
                tray,
                replace(opts, shape="optimise", orientation="path"),
                baseline=False,
            )
            counter.n += r.n_evaluations
            fir = (r.candidate, r.evaluation)
            s, sd, _ = r.candidate.profile(opts.dt)
            warm.append(knot_law_from_profile(s, sd, knots))

        def evaluate(laws: Sequence[KnotLaw]) -> list[Evaluation]:
            return evaluate_candidates(path, tray, laws, opts)

        if free_bound is not None:
            warm.append(free_bound)
        if opts.orientation_warm_tilt is not None:
            warm.append(_compensated_warm_start(path, tray, opts, knots, counter))
        best = ocp_optimize(path, tray, evaluate, opts, warm, bound_law, counter)
        if fir is not None and fir[1].duration < best[1].duration:
            best = fir
    elif opts.shape == "spline":
        from sloshlab.design.ocp import rigid_body_bound as _rigid
        from sloshlab.design.spline import (
            spline_from_law,
            spline_from_progress,
            spline_optimize,
        )

        bound_law = _rigid(path, opts, n_knots=max(opts.ocp_knots, 20))
        rigid = bound_law.duration(opts.dt)
        lim = _limits(tray, opts)
        nw = opts.spline_weights
        warm_sp = [
            SplineLaw(bound_law.total, (1.0,) * nw),
            spline_from_law(bound_law, opts.dt, nw),
            # the knot law starts at full acceleration: smoothed, a spline can follow
            *(
                spline_from_progress(
                    _smoothed_law(bound_law.profile(opts.dt), opts.dt, w)[0],
                    opts.dt,
                    nw,
                )
                for w in SPLINE_WARM_SMOOTHING
            ),
        ]

        def evaluate_sp_kin(laws: Sequence[SplineLaw]) -> list[Evaluation]:
            return evaluate_candidates(path, tray, laws, opts, sloshing=False)

        def evaluate_sp(laws: Sequence[SplineLaw]) -> list[Evaluation]:
            return evaluate_candidates(path, tray, laws, opts)

        # the smooth law's own bound (joint limits alone, the tilt included)
        bound_sp = spline_optimize(
            path, evaluate_sp_kin, replace(opts, tilt_knots=0), lim, warm_sp, counter
        )
        if opts.tilt is not None:
            rigid_tilt = bound_sp[1].duration
        best = spline_optimize(
            path, evaluate_sp, opts, lim, [*warm_sp, bound_sp[0]], counter
        )
        if rigid_tilt is not None:
            # a local search: the optimum (joint limits kept too) may beat it
            rigid_tilt = min(rigid_tilt, best[1].duration)
    elif opts.shape == "trapezoidal":
        best = _shortest(path, tray, opts, (0.5, 0.5), filt, counter)
    elif opts.shape == "fixed":
        best = _shortest(path, tray, opts, opts.ratios, filt, counter)
    else:
        cache: dict[tuple[float, float], tuple[Candidate, Evaluation]] = {}

        def objective(r: NDArray[np.float64]) -> float:
            key = (round(float(r[0]), 4), round(float(r[1]), 4))
            if key not in cache:
                try:
                    cache[key] = _shortest(path, tray, opts, key, filt, counter)
                except LimitError:
                    return 1e6
            return cache[key][1].duration

        lo, hi = opts.ratio_bounds
        res = differential_evolution(
            objective,
            bounds=[(lo, hi), (lo, hi)],
            maxiter=opts.max_iterations,
            popsize=opts.popsize,
            seed=opts.seed,
            polish=False,
            tol=1e-3,
            x0=np.clip([0.5, 0.5], lo, hi),
        )
        if not cache:
            msg = "no feasible law shape found"
            raise LimitError(msg)
        key = (round(float(res.x[0]), 4), round(float(res.x[1]), 4))
        best = cache.get(key) or min(cache.values(), key=lambda ce: ce[1].duration)
        best = min([best, *cache.values()], key=lambda ce: ce[1].duration)
        if opts.shape == "freeform":
            best = _freeform(path, tray, opts, best, filt, counter)
    kin_cache: dict[tuple[float, float], float] = {}
    kin_opts = opts
    if rigid is not None:
        kin_cache[(0.0, 0.0)] = rigid

    def kin_objective(r: NDArray[np.float64]) -> float:
        key = (round(float(r[0]), 4), round(float(r[1]), 4))
        if key not in kin_cache:
            kin_cache[key] = _shortest(
                path, tray, kin_opts, key, (None, 0.0), counter, sloshing=False
            )[1].duration
        return kin_cache[key]

    lo_r, hi_r = opts.ratio_bounds
    if rigid is None:
        differential_evolution(
            kin_objective,
            bounds=[(lo_r, hi_r), (lo_r, hi_r)],
            maxiter=opts.max_iterations,
            popsize=opts.popsize,
            seed=opts.seed,
            polish=False,
            tol=1e-3,
        )
    kin_bound = min(kin_cache.values())
    base = None
    if baseline:
        plain = opts.tilt is None and opts.law_smoothing == 0.0
        if opts.shape == "trapezoidal" and not opts.exp_filter and plain:
            thesis = (Candidate(best[0].durations), best[1])
        if thesis is None or not plain:
            # the unshaped motion: the thesis law, no filter, no tilt, no smoothing
            thesis = _shortest(
                path,
                tray,
                replace(
                    opts,
                    exp_filter=False,
                    tilt=None,
                    orientation="path",
                    tilt_free=False,
                    tilt_knots=0,
                    law_smoothing=0.0,
                ),
                (0.5, 0.5),
                (None, 0.0),
                counter,
            )
        base = thesis
    cand, ev = best
    mo = _realise(path, [cand], opts, settle=opts.settle, tray=tray)
    n = mo.lengths[0]
    ms = tray_motions_batch(mo.t, mo.tcp2world, tray)[0]
    preds = {m: predict_trays([ms], tray, m)[0] for m in opts.models}
    return DesignResult(
        candidate=cand,
        evaluation=ev,
        t=mo.t[:n],
        q=mo.q[0, :n],
        qd=mo.qd[0, :n],
        qdd=mo.qdd[0, :n],
        tcp2world=mo.tcp2world[0, :n],
        predictions=preds,
        eta_lim=_limits(tray, opts),
        baseline=base,
        kinematic_bound=kin_bound,
        n_evaluations=counter.n,
        wall_time=time.perf_counter() - t0,
        options=opts,
        rigid_body_bound=rigid,
        rigid_body_bound_tilt=rigid_tilt,
        tilt_angle=None if mo.tilt is None else mo.tilt[0, :n],
        solver=solver,
    )


def _shooting(
    path: DesignPath, tray: Tray, opts: DesignOptions, counter: _Counter
) -> tuple[
    tuple[Law, Evaluation],
    float,
    float | None,
    tuple[Candidate, Evaluation],
    SolverReport,
]:
    """``ocp_solver="ipopt"``: the bounds, the baseline and the shooting optimum."""
    from sloshlab.design.ocp import rigid_body_bound as _rigid
    from sloshlab.design.shooting import shooting_optimize

    bound_law = _rigid(path, opts, n_knots=opts.ocp_knots)
    rigid = bound_law.duration(opts.dt)
    thesis = _shortest(
        path, tray, replace(opts, orientation="path"), (0.5, 0.5), (None, 0.0), counter
    )

    def evaluate(laws: Sequence[Law]) -> list[Evaluation]:
        counter.n += len(laws)
        return evaluate_candidates(path, tray, laws, opts)

    # (no rigid-body bound with the orientation free here: the same problem without
    # the liquid costs as much as the optimum, and on the lab's arc it is the knot
    # law's bound, 1.478 vs 1.474 s: docs/notes/issue-13.md, Session 5)
    rigid_tilt: float | None = None
    # warm start: a 7th-order rest-to-rest law 1.25 times the rigid-body bound, the
    # liquid rolled out (infeasible). On the lab's arc the feasible thesis law
    # (3.07 s) as the start ended at 1.702 s after 400 iterations, this one at
    # 1.485 s after 249 (docs/notes/issue-13.md, Session 5)
    pivot = _orientation_pivot(path, tray, opts) if opts.orientation == "free" else None
    law, ev, report = shooting_optimize(
        path,
        tray,
        opts,
        evaluate,
        warm=WARM_FACTOR * rigid,
        eta_lim=_limits(tray, opts),
        pivot=pivot,
    )
    return (law, ev), rigid, rigid_tilt, thesis, report


def robustness_sweep(
    result: DesignResult,
    path: DesignPath,
    tray: Tray,
    ranges: RobustRanges | None = None,
    *,
    models: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Peaks of the optimised motion over the 27-point grid of liquid variants.

    Serial over the variants (each one batched over the containers).

    Returns
    -------
    list of dict
        One per variant and model: ``variant``, ``model``, ``peaks_m`` (list per
        container), ``worst_margin_m`` (min of ``eta_lim - peak``), ``ok`` (>= 0).
    """
    rng = ranges or RobustRanges()
    opts = result.options
    mo = _realise(path, [result.candidate], opts, settle=opts.settle, tray=tray)
    ms = tray_motions_batch(mo.t, mo.tcp2world, tray)[0]
    per = [rng.variants(c.container, full=True) for c in tray.containers]
    rows: list[dict[str, Any]] = []
    for model in models or opts.models:
        for k in range(len(per[0])):
            cs = [per[i][k][1] for i in range(len(per))]
            pk = predict_trays([ms], tray, model, containers=cs)[0].peaks
            worst = float((result.eta_lim - pk).min())
            rows.append(
                {
                    "variant": per[0][k][0],
                    "model": model,
                    "peaks_m": [float(x) for x in pk],
                    "worst_margin_m": worst,
                    "ok": worst >= 0.0,
                }
            )
    return rows
