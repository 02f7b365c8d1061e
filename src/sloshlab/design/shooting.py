"""Minimum-time motion along a path by direct multiple shooting (CasADi + IPOPT).

``DesignOptions(shape="ocp", ocp_solver="ipopt")``: the time law and, with
``orientation="free"``, the tray's tilt are free functions of time, searched with exact
derivatives by IPOPT (the lab's own tool, reference ``antisloshing.md`` §3.2), with the
liquid's dynamics inside the problem. It needs the ``design`` extra (``casadi``).

Formulation (``N`` intervals of ``T / N``, ``T`` free):

* path state ``z = (s, alpha, beta)`` (only ``s`` with ``orientation="path"``): the
  progress of :class:`~sloshlab.design.optimize.DesignPath` and the tilt about the
  nominal tray's own ``x`` and ``y`` axes, the rotation vector ``(alpha, beta, 0)`` of
  :func:`~sloshlab.design.orientation.oriented_poses` about the declared pivot; a
  double integrator with piecewise-constant ``z''`` (the controls), integrated
  exactly;
* joints without IK inside the problem: sloshlab's IK of the turned path
  (:func:`~sloshlab.design.tilt.tilted_joints`) tabulated on ``ocp_table_s`` values of
  ``s`` times a square tilt grid, fitted per ``s`` by a quadratic in ``(alpha,
  beta)`` and interpolated by cubic B-splines of ``s`` (the tables run two samples
  past both ends of the path: a B-spline's derivatives vanish outside its grid, and
  the motion ends at ``s = 1`` exactly, braking); ``q'``, ``q''`` by exact
  differentiation; position, speed and acceleration limits (times
  ``ocp_limit_use``) at both ends of every interval;
* liquid: the multimode equations of :mod:`sloshlab.sloshing.models.multimode` with
  sloshlab's parameters, per container, driven by the specific force, angular velocity
  and angular acceleration of the container's twist-free frame, all exact derivatives
  of its pose. The problem's frame ``Q`` is the minimal rotation from world ``z`` to
  the axis, which spins about it at ``w3`` when the tilt's direction turns, while the
  equations hold in a twist-free frame (sloshlab's
  :func:`~sloshlab.sloshing.motion.twist_free_frame`, by integration): written in
  ``Q`` they gain the spin's Coriolis, Euler and centrifugal terms and ``W'`` gains
  ``w3 J W`` (the wall height is the same in both). These ``3 n_c + 6`` inputs are lifted to variables at ``2 ocp_substeps + 1`` points of
  every interval (so RK4 needs no nested derivatives of the kinematics); RK4 with
  ``ocp_substeps`` substeps per interval; the wall height after every substep of the
  motion and of a rest tail at most the internal limit;
* objective: ``T`` plus ``1e-4`` times the mean squared control step (scaled).

The internal model is always multimode. The result is then *checked by sloshlab
itself*, as every other law shape is (:func:`~sloshlab.design.optimize.evaluate_candidates`:
exact IK of the sampled law, finite-difference joint rates, every model of
``DesignOptions.models`` and every liquid variant of ``robust``); where the check
fails, the fastest of a few uniform slow-downs of the law (``SLOWDOWNS``, up to 6 %)
that passes is taken; if none does, the internal limits are tightened and the
problem is solved again from the last solution (``ocp_rounds`` times at most): a
container over the check's limit gets the check's limit less its bias, the check's peak
less the problem's own liquid for the same controls (integrated from rest: what the
problem cannot see, chiefly the peaks between its constrained points), and the joint
limits are scaled by the check's worst ratio.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.design._law import NoFilterLaw
from sloshlab.errors import ConfigError, LimitError

if TYPE_CHECKING:
    from sloshlab.design.optimize import DesignOptions, DesignPath, Evaluation
    from sloshlab.sloshing.tray import Tray

__all__ = ["ShootingLaw", "SolverReport", "shooting_optimize"]

log = logging.getLogger(__name__)

#: Rest intervals after the motion in which the liquid is still constrained, and
#: their length [s] (0.5 s in all: past the first wall peak of the free sloshing).
TAIL_INTERVALS = 25
TAIL_DT = 0.02
#: Slow-downs (duration factors) tried on a solve that fails sloshlab's check, before
#: the internal limits are tightened and it is solved again.
SLOWDOWNS = (1.002, 1.005, 1.01, 1.015, 1.02, 1.03, 1.04, 1.06)
#: The first solve's internal limit is the check's less this [m]: the peaks between
#: the constrained points, which the problem cannot see (0.01-0.1 mm on the lab's
#: arc at 60 intervals and 2 substeps, 0.17 mm on a 20-interval problem).
FIRST_ALLOWANCE = 1e-4
#: Below the check's limit by this much more than the measured model bias, on a
#: tightened round [m].
BIAS_ALLOWANCE = 2e-5
#: Weight of the mean squared control step in the objective [s per unit].
SMOOTH_WEIGHT = 1e-4


@dataclass(frozen=True, slots=True)
class ShootingLaw(NoFilterLaw):
    """Rest-to-rest law with piecewise-constant ``s''`` (and tilt accelerations).

    Attributes
    ----------
    total : float
        Duration of the continuous law [s].
    controls : tuple of tuple of float
        Per interval (``N`` of ``total / N``): ``s''`` [1/s^2], then with a free
        orientation ``alpha''`` and ``beta''`` [rad/s^2].
    """

    total: float
    controls: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        u = np.asarray(self.controls, dtype=np.float64)
        if not (math.isfinite(self.total) and self.total > 0):
            msg = f"ShootingLaw: total must be a positive finite duration, got {self.total!r}"
            raise ConfigError(msg)
        if u.ndim != 2 or u.shape[0] < 1 or u.shape[1] not in (1, 3):
            msg = f"ShootingLaw: controls must be (N, 1) or (N, 3), got shape {u.shape}"
            raise ConfigError(msg)
        if not np.isfinite(u).all():
            k = int(np.flatnonzero(~np.isfinite(u).all(axis=1))[0])
            msg = f"ShootingLaw: control of interval {k} is not finite: {u[k].tolist()}"
            raise ConfigError(msg)

    @property
    def durations(self) -> tuple[float, ...]:
        """Interval durations [s] (``N`` equal values)."""
        n = len(self.controls)
        return (self.total / n,) * n

    @property
    def orientation(self) -> None:
        """The tilt is a function of time (:meth:`angles`), not of the progress."""
        return None

    def _sampled(self, dt: float) -> tuple[NDArray[np.float64], ...]:
        # n samples at dt: the law is slowed by at most one sample so that it ends on
        # the grid (time scale lam <= 1 applied to t, so rates scale by lam, lam^2)
        u = np.asarray(self.controls, dtype=np.float64)
        n_int = u.shape[0]
        n = int(math.ceil(self.total / dt - 1e-9)) + 1
        lam = self.total / ((n - 1) * dt)
        h = self.total / n_int
        z0 = np.zeros((n_int + 1, u.shape[1]))
        v0 = np.zeros_like(z0)
        for k in range(n_int):
            z0[k + 1] = z0[k] + v0[k] * h + 0.5 * u[k] * h * h
            v0[k + 1] = v0[k] + u[k] * h
        t = np.arange(n) * dt * lam
        k = np.minimum((t / h).astype(int), n_int - 1)
        tau = (t - k * h)[:, None]
        z = z0[k] + v0[k] * tau + 0.5 * u[k] * tau**2
        zd = (v0[k] + u[k] * tau) * lam
        zdd = u[k] * lam**2
        # the ends exactly at rest (the integration's end error is ~1e-14)
        z[-1] = 0.0
        z[-1, 0] = 1.0
        zd[-1] = 0.0
        zdd[-1] = 0.0
        z[:, 0] = np.clip(z[:, 0], 0.0, 1.0)
        return z, zd, zdd

    def profile(
        self, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Progress ``s``, ``s_dot`` [1/s] and ``s_ddot`` [1/s^2] at ``dt``, shape (n,)."""
        z, zd, zdd = self._sampled(dt)
        return z[:, 0].copy(), zd[:, 0].copy(), zdd[:, 0].copy()

    def angles(self, dt: float) -> NDArray[np.float64] | None:
        """Tilt ``(alpha, beta)`` [rad] at ``dt``, shape (n, 2); None: no free tilt."""
        u = np.asarray(self.controls)
        if u.shape[1] < 3:
            return None
        return self._sampled(dt)[0][:, 1:3].copy()

    def duration(self, dt: float) -> float:
        """Duration of the sampled law [s] (a multiple of ``dt``)."""
        return float(math.ceil(self.total / dt - 1e-9) * dt)

    def scaled(self, lam: float) -> ShootingLaw:
        """Return the law ``lam`` times faster in ``s''`` (duration / sqrt(lam)), same path."""
        return ShootingLaw(
            self.total / math.sqrt(lam),
            tuple(tuple(float(v) * lam for v in row) for row in self.controls),
        )


@dataclass(slots=True)
class SolverReport:
    """What IPOPT did, round by round (``DesignResult.solver``).

    Attributes
    ----------
    rounds : list of dict
        Per solve: IPOPT's ``return_status``, ``iterations``, ``wall_s``, the
        internal limits used (``eta_max_mm`` per container, ``limit_use``), the
        internal model's peak and the sloshlab check's duration and margin.
    wall_s : float
        Seconds in all, table and checks included.
    table_fit_error_rad : float
        Largest joint error of the quadratic tilt fit on the IK table [rad].
    """

    rounds: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    table_fit_error_rad: float = 0.0


def _ca() -> Any:
    return require(
        "casadi", extra="design", purpose="shape='ocp' with ocp_solver='ipopt'"
    )


def _rotvec(ca: Any, a: Any, b: Any) -> Any:
    """Rotation matrix of the rotation vector ``(a, b, 0)`` (Rodrigues, series in theta^2)."""
    t2 = a * a + b * b
    # sin(t)/t and (1 - cos t)/t^2 to t^10: error < 4e-13 for |t| <= 0.6 rad
    f1 = 1 - t2 / 6 + t2**2 / 120 - t2**3 / 5040 + t2**4 / 362880 - t2**5 / 39916800
    f2 = (
        0.5
        - t2 / 24
        + t2**2 / 720
        - t2**3 / 40320
        + t2**4 / 3628800
        - t2**5 / 479001600
    )
    K = ca.vertcat(ca.horzcat(0, 0, b), ca.horzcat(0, 0, -a), ca.horzcat(-b, a, 0))
    return ca.SX.eye(3) + f1 * K + f2 * (K @ K)


@dataclass(slots=True)
class _Tables:
    s: NDArray[np.float64]
    tilt: NDArray[np.float64] | None
    coef: NDArray[np.float64]  # (ns, 6, n_basis): q = coef @ basis(alpha, beta)
    pose: NDArray[np.float64]  # (ns, 12): position, then the rotation row-major
    fit_error: float


def _tables(
    path: DesignPath,
    opts: DesignOptions,
    pivot: NDArray[np.float64] | None,
) -> _Tables:
    """IK of the path on the table grid, turned about ``pivot`` (None: not turned)."""
    from sloshlab.design.orientation import oriented_poses
    from sloshlab.design.tilt import tilted_joints

    # two samples past each end: a B-spline's derivatives vanish outside its grid,
    # and the ends (s = 1 exactly, or a rounding past it) must keep the path's
    ns = opts.ocp_table_s + 4
    step = 1.0 / (opts.ocp_table_s - 1)
    s = np.linspace(-2 * step, 1.0 + 2 * step, ns)
    q0 = path.extrapolated(s)
    T0 = path.robot.fk(q0) @ path.flange2tcp
    pose = np.concatenate([T0[:, :3, 3], T0[:, :3, :3].reshape(ns, 9)], axis=1)
    if pivot is None:
        return _Tables(s, None, q0[:, :, None], pose, 0.0)
    na = 9
    a = np.linspace(-opts.ocp_tilt_max, opts.ocp_tilt_max, na)
    ang = np.stack(np.meshgrid(a, a, indexing="ij"), -1).reshape(-1, 2)  # (na^2, 2)
    T0g = np.broadcast_to(T0, (ang.shape[0], ns, 4, 4))
    poses, _ = oriented_poses(
        T0g,
        np.broadcast_to(ang[:, None, :], (ang.shape[0], ns, 2)),
        pivot,
    )
    qn = np.broadcast_to(q0, (ang.shape[0], ns, 6))
    # dt = 1 s: the table's s-steps are not time steps (the jump test is moot here)
    qt, ok = tilted_joints(path.robot, path.flange2tcp, poses, np.array(qn), 1.0)
    if not ok.all():
        worst = float(np.abs(ang[~ok]).max())
        msg = (
            f"the tilted path has no continuous IK branch on {int((~ok).sum())} of "
            f"{ok.size} tilt rows (up to {worst:.3f} rad); lower ocp_tilt_max "
            f"({opts.ocp_tilt_max} rad)"
        )
        raise LimitError(msg)
    A, B = ang[:, 0], ang[:, 1]
    basis = np.stack([np.ones_like(A), A, B, A * A, A * B, B * B], -1)  # (na^2, 6)
    # per s: least squares over the tilt grid, all joints at once
    rhs = np.moveaxis(qt, 0, 1).reshape(ns, na * na, 6)  # (ns, na^2, 6)
    coef = np.linalg.lstsq(
        basis, np.moveaxis(rhs, 1, 0).reshape(na * na, -1), rcond=None
    )[0]
    coef = np.asarray(coef, dtype=np.float64).reshape(6, ns, 6)  # (basis, ns, joint)
    fit = np.einsum("gb,bsj->sgj", basis, coef)
    err = float(np.abs(fit - rhs).max())
    return _Tables(s, a, np.moveaxis(coef, 0, 2), pose, err)


@dataclass(slots=True)
class _Problem:
    nz: int
    nc: int
    n_modes: int
    nk: int
    joint: Any  # (z, zd, zdd) -> q, qd, qdd
    kin: Any  # (z, zd, zdd) -> (nk,) container inputs
    step: Any  # (x, K (nk, points), h) -> x+
    points: int  # kinematic points per interval (2 substeps + 1)
    eta2: Any  # x -> (nc,) squared wall height [m^2]
    k_rest: NDArray[np.float64]


def _problem(
    tab: _Tables, tray: Tray, pivot: NDArray[np.float64], substeps: int = 2
) -> _Problem:
    """Build the CasADi functions of the kinematics, the joints and the liquid."""
    from sloshlab.sloshing._specs import _params, _spec

    ca = _ca()
    free = tab.tilt is not None
    nz = 3 if free else 1
    zz = ca.SX.sym("z", nz)
    zd = ca.SX.sym("zd", nz)
    zdd = ca.SX.sym("zdd", nz)
    nb = tab.coef.shape[2]
    cfun = ca.interpolant(
        "qc", "bspline", [tab.s], tab.coef.reshape(len(tab.s), -1).ravel()
    )
    cz = ca.reshape(cfun(zz[0]), nb, 6).T  # (joint, basis)
    if free:
        al, be = zz[1], zz[2]
        qz = cz @ ca.vertcat(1, al, be, al * al, al * be, be * be)
    else:
        qz = cz
    qd = ca.jtimes(qz, zz, zd)
    qdd = ca.jtimes(qd, zz, zd) + ca.jtimes(qz, zz, zdd)
    joint = ca.Function("joint", [zz, zd, zdd], [qz, qd, qdd])

    pfun = ca.interpolant("pose", "bspline", [tab.s], tab.pose.ravel())
    pr = pfun(zz[0])
    R0 = ca.reshape(pr[3:], 3, 3).T  # the table holds rows
    if free:
        R = R0 @ _rotvec(ca, zz[1], zz[2])
        c = ca.DM(pivot)
        p = pr[:3] + R0 @ c - R @ c  # the pivot keeps its nominal path
    else:
        R, p = R0, pr[:3]
    ax = R[:, 2]
    vx = ca.skew(ca.vertcat(-ax[1], ax[0], 0))
    # twist-free container frame: the minimal rotation from world z to the axis
    Q = ca.SX.eye(3) + vx + (vx @ vx) / (1 + ax[2])
    Qv = ca.reshape(Q, 9, 1)
    Qd = ca.reshape(ca.jtimes(Qv, zz, zd), 3, 3)
    Qdd = ca.reshape(
        ca.jtimes(ca.jtimes(Qv, zz, zd), zz, zd) + ca.jtimes(Qv, zz, zdd), 3, 3
    )
    Wm = Q.T @ Qd
    Wdm = Q.T @ Qdd
    W = ca.vertcat(0.5 * (Wm[2, 1] - Wm[1, 2]), 0.5 * (Wm[0, 2] - Wm[2, 0]))
    Wd = ca.vertcat(0.5 * (Wdm[2, 1] - Wdm[1, 2]), 0.5 * (Wdm[0, 2] - Wdm[2, 0]))
    # Q spins about the axis (the minimal rotation from z is not twist-free): its
    # spin and spin rate turn the liquid's equations (which hold in a twist-free
    # frame) into Q's, below
    spin = ca.vertcat(0.5 * (Wm[1, 0] - Wm[0, 1]), 0.5 * (Wdm[1, 0] - Wdm[0, 1]))
    params = [_params(_spec("multimode"), tc.container)[0] for tc in tray.containers]
    n_modes = int(params[0][0])
    if any(int(pv[0]) != n_modes for pv in params):
        msg = "ocp_solver='ipopt' needs the same number of modes in every container"
        raise ConfigError(msg)
    forces = []
    for tc, pv in zip(tray.containers, params, strict=True):
        o = p + R @ ca.DM(np.asarray(tc.position, dtype=np.float64))
        od = ca.jtimes(o, zz, zd)
        odd = ca.jtimes(od, zz, zd) + ca.jtimes(o, zz, zdd)
        forces.append(Q.T @ (odd + ca.DM([0.0, 0.0, float(pv[1])])))
    kin_out = ca.vertcat(*forces, W, Wd, spin)
    kin = ca.Function("kin", [zz, zd, zdd], [kin_out])
    nc = len(params)
    nk = 3 * nc + 6
    nsl = 4 * n_modes
    x = ca.SX.sym("x", nc * nsl)
    k = ca.SX.sym("k", nk)
    w1, w2, wd1, wd2 = k[3 * nc], k[3 * nc + 1], k[3 * nc + 2], k[3 * nc + 3]
    w3, wd3 = k[3 * nc + 4], k[3 * nc + 5]
    ww = w1 * w1 + w2 * w2
    rhs = []
    etas = []
    for j, pv in enumerate(params):
        xs = x[j * nsl : (j + 1) * nsl]
        s1, s2, s3 = k[3 * j], k[3 * j + 1], k[3 * j + 2]
        g = float(pv[1])
        dq, dv = [], []
        e1: Any = 0
        e2: Any = 0
        for i in range(n_modes):
            w, zeta, H, gam = (float(v) for v in pv[2 + 4 * i : 6 + 4 * i])
            q1, q2 = xs[2 * i], xs[2 * i + 1]
            v1, v2 = xs[2 * n_modes + 2 * i], xs[2 * n_modes + 2 * i + 1]
            kap = -(w * w / g) * (s3 - ww * H)
            dq += [v1, v2]
            # in Q, spinning at w3: q_F = Rz(psi) q, psi' = w3, gives the Coriolis,
            # Euler and centrifugal terms of the spin, and W'_F = Rz(psi) (W' + w3 J W)
            c1 = 2 * (v2 + zeta * w * q2) * w3 + wd3 * q2 + w3 * w3 * q1 - H * w3 * w1
            c2 = -2 * (v1 + zeta * w * q1) * w3 - wd3 * q1 + w3 * w3 * q2 - H * w3 * w2
            f1 = -2 * zeta * w * v1 + (kap + w2 * w2) * q1 - w1 * w2 * q2 - H * wd2 - s1
            f2 = -2 * zeta * w * v2 + (kap + w1 * w1) * q2 - w1 * w2 * q1 + H * wd1 - s2
            dv += [f1 + c1, f2 + c2]
            e1 += gam * q1
            e2 += gam * q2
        rhs += [ca.vertcat(*dq), ca.vertcat(*dv)]
        etas.append(e1 * e1 + e2 * e2)
    f = ca.Function("f", [x, k], [ca.vertcat(*rhs)])
    # RK4 substeps per interval: the inputs at 2 * substeps + 1 equally spaced points
    P = 2 * substeps + 1
    kk = ca.SX.sym("k", nk, P)
    h = ca.SX.sym("h")
    hs = h / substeps
    xn = x
    subs = []
    for m in range(substeps):
        k0, kh, k1 = kk[:, 2 * m], kk[:, 2 * m + 1], kk[:, 2 * m + 2]
        r1 = f(xn, k0)
        r2 = f(xn + hs / 2 * r1, kh)
        r3 = f(xn + hs / 2 * r2, kh)
        r4 = f(xn + hs * r3, k1)
        xn = xn + hs / 6 * (r1 + 2 * r2 + 2 * r3 + r4)
        subs.append(xn)
    # the end state, and the states after every substep (the wall height is
    # constrained there too: only at the nodes, the optimum would peak between them)
    step = ca.Function("step", [x, kk, h], [xn, ca.horzcat(*subs)])
    eta2 = ca.Function("eta2", [x], [ca.vertcat(*etas)])
    end = np.zeros(nz)
    end[0] = 1.0
    k_rest = np.asarray(kin(end, np.zeros(nz), np.zeros(nz))).ravel()
    return _Problem(nz, nc, n_modes, nk, joint, kin, step, P, eta2, k_rest)


def _smoothstep_controls(n: int, duration: float, nz: int) -> NDArray[np.float64]:
    """Return the controls (nz, n) of the 7th-order rest-to-rest law of ``s``."""
    tau = (np.arange(n) + 0.5) / n
    sdd = 420 * tau**2 - 1680 * tau**3 + 2100 * tau**4 - 840 * tau**5
    u = np.zeros((nz, n))
    u[0] = sdd / duration**2
    return u


def _controls_from_law(
    law: Any, dt: float, n: int, nz: int
) -> tuple[float, NDArray[np.float64]]:
    """Duration and controls (nz, n) of the law closest to a sampled one (a warm start).

    ``s''`` per interval is the change of the law's ``s_dot`` between the interval's
    ends, then scaled so that the piecewise-quadratic ``s`` ends at 1.
    """
    _, sd, _ = law.profile(dt)
    T = (sd.shape[0] - 1) * dt
    t = np.arange(sd.shape[0]) * dt
    v = np.interp(np.linspace(0.0, T, n + 1), t, sd)
    v[0] = v[-1] = 0.0
    h = T / n
    u = np.zeros((nz, n))
    u[0] = np.diff(v) / h
    # s(T) of these controls: the trapezoid sum of the node speeds
    end = float(h * (v[:-1] + v[1:]).sum() / 2)
    u[0] /= end
    return T, u


@dataclass(slots=True)
class _Solution:
    T: float
    U: NDArray[np.float64]  # (nz, N)
    status: str
    iterations: int
    wall_s: float
    internal_peak_mm: list[float]


def _rollout(
    pb: _Problem, T: float, U: NDArray[np.float64], n_tail: int
) -> dict[str, NDArray[np.float64]]:
    """Every state of the problem for given controls (the warm start)."""
    N = U.shape[1]
    h = T / N
    Z = np.zeros((pb.nz, N + 1))
    Zd = np.zeros_like(Z)
    for k in range(N):
        Z[:, k + 1] = Z[:, k] + h * Zd[:, k] + 0.5 * h * h * U[:, k]
        Zd[:, k + 1] = Zd[:, k] + h * U[:, k]
    P = pb.points
    tau = np.arange(P) * h / (P - 1)
    # interval-major columns: interval k, point j at column k P + j
    zs = Z[:, :-1, None] + tau * Zd[:, :-1, None] + 0.5 * tau**2 * U[:, :, None]
    zds = Zd[:, :-1, None] + tau * U[:, :, None]
    us = np.repeat(U[:, :, None], P, axis=2)
    Kall = np.asarray(
        pb.kin.map(P * N)(
            zs.reshape(pb.nz, -1), zds.reshape(pb.nz, -1), us.reshape(pb.nz, -1)
        )
    )
    nx = pb.nc * 4 * pb.n_modes
    X = np.zeros((nx, N + 1 + n_tail))
    subs = []
    for k in range(N):
        xn, sk = pb.step(X[:, k], Kall[:, k * P : (k + 1) * P], h)
        X[:, k + 1] = np.asarray(xn).ravel()
        subs.append(np.asarray(sk))
    kr = np.repeat(pb.k_rest[:, None], P, axis=1)
    for k in range(N, N + n_tail):
        xn, sk = pb.step(X[:, k], kr, TAIL_DT)
        X[:, k + 1] = np.asarray(xn).ravel()
        subs.append(np.asarray(sk))
    # the wall height where the problem constrains it: after every substep of the
    # motion and of the tail
    pts = np.concatenate(subs, axis=1)
    eta = np.sqrt(np.maximum(np.asarray(pb.eta2.map(pts.shape[1])(pts)), 0.0))
    return {"Z": Z, "Zd": Zd, "K": Kall, "X": X, "eta": eta}


def _solve(
    pb: _Problem,
    path: DesignPath,
    opts: DesignOptions,
    *,
    eta_max: NDArray[np.float64] | None,
    limit_use: float,
    warm: tuple[float, NDArray[np.float64]],
    T_range: tuple[float, float],
) -> _Solution:
    """One IPOPT solve; ``eta_max`` None: joint limits only (no liquid)."""
    ca = _ca()
    N = opts.ocp_intervals
    Nt = TAIL_INTERVALS if eta_max is not None else 0
    nz = pb.nz
    robot = path.robot
    opti = ca.Opti()
    Z = opti.variable(nz, N + 1)
    Zd = opti.variable(nz, N + 1)
    U = opti.variable(nz, N)
    T = opti.variable()
    h = T / N
    opti.subject_to(Z[:, 1:] == Z[:, :-1] + h * Zd[:, :-1] + (h * h / 2) * U)
    opti.subject_to(Zd[:, 1:] == Zd[:, :-1] + h * U)
    opti.subject_to(Z[:, 0] == 0)
    opti.subject_to(Zd[:, 0] == 0)
    opti.subject_to(Z[0, N] == 1)
    if nz > 1:
        opti.subject_to(Z[1:, N] == 0)
        tmax = opts.ocp_tilt_max
        opti.subject_to(opti.bounded(-tmax, ca.vec(Z[1:, :]), tmax))
    opti.subject_to(Zd[:, N] == 0)
    opti.subject_to(Zd[0, :] >= 0)
    opti.subject_to(opti.bounded(T_range[0], T, T_range[1]))
    # joint limits at both ends of every interval
    vmax = robot.velocity_limits / opts.speed_factor * limit_use
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    q, qd, qdd = pb.joint.map(2 * N)(
        ca.horzcat(Z[:, :-1], Z[:, 1:]),
        ca.horzcat(Zd[:, :-1], Zd[:, 1:]),
        ca.horzcat(U, U),
    )
    rep = (1, 2 * N)
    opti.subject_to(
        opti.bounded(ca.repmat(ca.DM(lo), *rep), q, ca.repmat(ca.DM(hi), *rep))
    )
    vm = ca.repmat(ca.DM(vmax), *rep)
    opti.subject_to(opti.bounded(-vm, qd, vm))
    if opts.accel_limits and robot.acceleration_limits is not None:
        am = ca.repmat(
            ca.DM(robot.acceleration_limits * opts.accel_factor * limit_use), *rep
        )
        opti.subject_to(opti.bounded(-am, qdd, am))
    T0, U0 = warm
    roll = _rollout(pb, T0, U0, Nt) if eta_max is not None else None
    if eta_max is not None:
        assert roll is not None
        nx = pb.nc * 4 * pb.n_modes
        X = opti.variable(nx, N + 1 + Nt)
        P = pb.points
        K = opti.variable(pb.nk, P * N)
        # the kinematics at P points of every interval, interval-major (as _rollout)
        zs, zds = [], []
        for j in range(P):
            tj = h * (j / (P - 1))
            zs.append(Z[:, :-1] + tj * Zd[:, :-1] + (tj * tj / 2) * U)
            zds.append(Zd[:, :-1] + tj * U)
        opti.subject_to(
            pb.kin.map(P * N)(
                ca.reshape(ca.vertcat(*zs), nz, P * N),
                ca.reshape(ca.vertcat(*zds), nz, P * N),
                ca.reshape(ca.repmat(U, P, 1), nz, P * N),
            )
            == K
        )
        opti.subject_to(X[:, 0] == 0)
        step, subs = pb.step.map(N)(X[:, :N], K, h)
        opti.subject_to(X[:, 1 : N + 1] == step)
        kr = ca.repmat(ca.DM(pb.k_rest), 1, P)
        tail, tail_subs = pb.step.map(Nt)(X[:, N : N + Nt], kr, TAIL_DT)
        opti.subject_to(X[:, N + 1 :] == tail)
        # the wall height after every substep of the motion and of the tail
        n_sub = subs.shape[1] + tail_subs.shape[1]
        e2 = pb.eta2.map(n_sub)(ca.horzcat(subs, tail_subs))
        lim2 = ca.repmat(ca.DM(eta_max**2), 1, n_sub)
        opti.subject_to(ca.vec(e2) <= ca.vec(lim2))
        opti.set_initial(X, roll["X"])
        opti.set_initial(K, roll["K"])
    dU = U[:, 1:] - U[:, :-1]
    scale = ca.DM([1.0, 10.0, 10.0][:nz])
    opti.minimize(T + SMOOTH_WEIGHT * ca.sumsqr(dU / ca.repmat(scale, 1, N - 1)) / N)
    Zw = np.zeros((nz, N + 1))
    Zdw = np.zeros_like(Zw)
    hw = T0 / N
    for k in range(N):
        Zw[:, k + 1] = Zw[:, k] + hw * Zdw[:, k] + 0.5 * hw * hw * U0[:, k]
        Zdw[:, k + 1] = Zdw[:, k] + hw * U0[:, k]
    opti.set_initial(Z, Zw)
    opti.set_initial(Zd, Zdw)
    opti.set_initial(U, U0)
    opti.set_initial(T, T0)
    opti.solver(
        "ipopt",
        {"expand": False, "print_time": False},
        {
            "max_iter": opts.ipopt_iterations,
            "tol": 1e-7,
            "print_level": 0,
            "sb": "yes",
        },
    )
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        getv = sol.value
    except RuntimeError:
        # not solved (iteration limit, failed step): the last iterate, which the
        # caller checks with sloshlab like any other candidate
        getv = opti.debug.value
    wall = time.perf_counter() - t0
    stats = opti.stats()
    Tv = float(getv(T))
    Uv = np.asarray(getv(U), dtype=np.float64).reshape(nz, N)
    peaks: list[float] = []
    if eta_max is not None and math.isfinite(Tv) and np.isfinite(Uv).all():
        # the problem's liquid for the returned controls, integrated from rest (not
        # IPOPT's state iterates, which meet the shooting defects only to its
        # tolerance)
        eta = _rollout(pb, Tv, Uv, Nt)["eta"]
        peaks = [float(x) for x in eta.max(axis=1) * 1e3]
    return _Solution(
        Tv,
        Uv,
        str(stats.get("return_status", "unknown")),
        int(stats.get("iter_count", -1)),
        wall,
        peaks,
    )


def _law(sol: _Solution) -> ShootingLaw:
    return ShootingLaw(sol.T, tuple(tuple(float(v) for v in col) for col in sol.U.T))


def _worst_peaks(ev: Evaluation) -> NDArray[np.float64]:
    """Per container: the worst peak over the checked models and liquid variants [m]."""
    worst = np.max([np.nanmax(pk, axis=0) for pk in ev.peaks.values()], axis=0)
    return np.asarray(worst, dtype=np.float64)


def shooting_optimize(
    path: DesignPath,
    tray: Tray,
    opts: DesignOptions,
    evaluate: Any,
    *,
    warm: Any,
    eta_lim: NDArray[np.float64],
    pivot: NDArray[np.float64] | None,
    sloshing: bool = True,
) -> tuple[ShootingLaw, Evaluation, SolverReport]:
    """Shortest law along ``path`` by multiple shooting (see the module doc).

    Parameters
    ----------
    path : DesignPath
    tray : Tray
    opts : DesignOptions
        ``shape="ocp"``, ``ocp_solver="ipopt"``; ``orientation`` "path" or "free".
    evaluate : callable
        ``evaluate(laws) -> list[Evaluation]``: sloshlab's check of candidate laws
        (:func:`~sloshlab.design.optimize.evaluate_candidates` with the options).
    warm : law or float
        Warm start: a law with ``profile(dt)`` (best a feasible one, e.g. the thesis
        law at its shortest feasible duration), untilted; or a duration [s] for a
        7th-order rest-to-rest law. Its duration sets the search range (0.3 to 3
        times it).
    eta_lim : ndarray, shape (n_containers,)
        Limit per container [m] (the options' margin is subtracted here).
    pivot : ndarray, shape (3,), or None
        Centre of the free tilt in the tray frame [m]; None with
        ``orientation="path"``.
    sloshing : bool, optional
        False: the joint limits alone (the rigid-body bound).

    Returns
    -------
    law : ShootingLaw
    evaluation : Evaluation
        sloshlab's check of ``law``.
    report : SolverReport

    Raises
    ------
    LimitError
        No round gives a law that passes sloshlab's check.
    """
    t_start = time.perf_counter()
    tab = _tables(path, opts, pivot)
    pb = _problem(tab, tray, np.zeros(3) if pivot is None else pivot, opts.ocp_substeps)
    report = SolverReport(table_fit_error_rad=tab.fit_error)
    check_lim = (
        np.asarray(eta_lim, dtype=np.float64) - opts.margin if sloshing else None
    )
    eta_max = None if check_lim is None else check_lim - FIRST_ALLOWANCE
    limit_use = opts.ocp_limit_use
    start = (
        (float(warm), _smoothstep_controls(opts.ocp_intervals, float(warm), pb.nz))
        if isinstance(warm, (int, float))
        else _controls_from_law(warm, opts.dt, opts.ocp_intervals, pb.nz)
    )
    T_range = (0.3 * start[0], 3.0 * start[0])
    best: tuple[ShootingLaw, Evaluation] | None = None
    for _ in range(opts.ocp_rounds):
        sol = _solve(
            pb,
            path,
            opts,
            eta_max=eta_max,
            limit_use=limit_use,
            warm=start,
            T_range=T_range,
        )
        if not (math.isfinite(sol.T) and np.isfinite(sol.U).all()):
            # IPOPT's last iterate is not a number: nothing to check or to go on from
            report.rounds.append(
                {
                    "return_status": sol.status,
                    "iterations": sol.iterations,
                    "wall_s": sol.wall_s,
                    "duration_s": math.nan,
                    "check_margin": -1.0,
                }
            )
            break
        law = _law(sol)
        ev = evaluate([law])[0]
        report.rounds.append(
            {
                "return_status": sol.status,
                "iterations": sol.iterations,
                "wall_s": sol.wall_s,
                "limit_use": limit_use,
                "eta_max_mm": None if eta_max is None else (eta_max * 1e3).tolist(),
                "internal_peak_mm": sol.internal_peak_mm,
                "duration_s": ev.duration,
                "check_margin": ev.margin,
            }
        )
        log.info(
            "ipopt round %d: %s after %d iterations (%.1f s), T %.4f s, margin %.4f",
            len(report.rounds),
            sol.status,
            sol.iterations,
            sol.wall_s,
            sol.T,
            ev.margin,
        )
        if not ev.feasible:
            # the nearest feasible slow-down of this law (one batched check)
            slow = [law.scaled(1.0 / f**2) for f in SLOWDOWNS]
            for f, lw, e in zip(SLOWDOWNS, slow, evaluate(slow), strict=True):
                if e.feasible:
                    law, ev = lw, e
                    report.rounds[-1]["slowed_down_by"] = f
                    report.rounds[-1]["duration_s"] = e.duration
                    report.rounds[-1]["check_margin"] = e.margin
                    break
        if ev.feasible and (best is None or ev.duration < best[1].duration):
            best = (law, ev)
        if ev.feasible:
            break
        # tighten what the check found violated, then solve again from here
        kin = max(ev.speed_ratio, ev.accel_ratio)
        if kin > 1.0 or not ev.position_ok:
            limit_use *= 0.995 / max(kin, 1.0)
        if eta_max is not None and check_lim is not None and ev.peaks:
            # per container over the check's limit: the next internal limit is the
            # check's limit less the check's excess over the problem's own liquid for
            # the same controls (a model bias, not IPOPT's convergence)
            worst = _worst_peaks(ev)
            bias = worst - np.asarray(sol.internal_peak_mm, dtype=np.float64) * 1e-3
            target = check_lim - np.maximum(bias, 0.0) - BIAS_ALLOWANCE
            eta_max = np.where(worst > check_lim, np.minimum(eta_max, target), eta_max)
            if (eta_max <= 0).any():
                break
        start = (sol.T, sol.U)
    report.wall_s = time.perf_counter() - t_start
    if best is None:
        last = report.rounds[-1]
        msg = (
            f"ocp_solver='ipopt': no law passed sloshlab's check in "
            f"{len(report.rounds)} rounds (last: IPOPT {last['return_status']}, "
            f"{last['duration_s']:.3f} s, check margin {last['check_margin']:.4f})"
        )
        raise LimitError(msg)
    return best[0], best[1], report
