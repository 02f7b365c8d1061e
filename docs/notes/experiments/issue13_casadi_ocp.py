"""Issue 13 experiment: the lab's arc as a joint-space optimal control (CasADi + IPOPT).

The question (``docs/notes/issue-13.md``, Session 4b): does a gradient-based OCP with
exact derivatives find a motion along the lab's arc of at most 1.564 s with every cup
at most 15 mm under sloshlab's multimode model and the Smart SiX limits?

Formulation (direct multiple shooting, RK4, ``N`` intervals of ``T / N``, free ``T``):

* states: the path progress ``s``, the tray tilt ``(alpha, beta)`` about the nominal
  tray's own x and y axes (``R = R0(s) Rx(alpha) Ry(beta)``, about the TCP), their
  rates, and per cup the multimode oscillators (3 modes, 2 directions: 12 states);
* controls: ``s''``, ``alpha''``, ``beta''`` (piecewise constant);
* joints: a cubic B-spline table ``q(s, alpha, beta)`` of sloshlab's IK (the branch
  nearest the untilted path, ``design.tilt.tilted_joints``); ``q'`` and ``q''`` by
  exact differentiation; position, speed and acceleration limits at both ends of each
  interval;
* liquid: sloshlab's multimode equations (``sloshing/models/multimode.py``) with its
  own parameters, driven by each cup's specific force, angular velocity and angular
  acceleration in the (minimal-rotation) container frame, all by exact
  differentiation of the cup's pose; the wall height at every node, during the motion
  and a rest tail, at most ``eta_lim - margin``;
* objective: ``T`` plus a small penalty on the control steps.

Every candidate is checked by sloshlab itself: sampled at 2 ms, turned, solved by
sloshlab's IK, written as a joints CSV, read back, ``check_joint_trajectory`` with
finite-difference accelerations, FK and ``predict_trays`` (multimode and P6D) with
1.5 s of rest. Not run by CI; needs ``pip install casadi`` and the lab data in
``../shared``. Run: ``python docs/notes/experiments/issue13_casadi_ocp.py -o DIR``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.design import DesignPath
from sloshlab.design.optimize import RobustRanges
from sloshlab.design.report import moving_part
from sloshlab.design.tilt import tilted_joints
from sloshlab.robots import get_robot
from sloshlab.robots.checks import check_joint_trajectory
from sloshlab.sloshing._specs import _params, _spec
from sloshlab.sloshing.tray import (
    Tray,
    load_tray,
    predict_trays,
    tray_motions_batch,
)
from sloshlab.trajectory.io import read_joint_csv, write_joint_csv

REPO = Path(__file__).resolve().parents[3]
SHARED = Path(os.environ.get("SLOSHLAB_SHARED", REPO.parent / "shared"))
ARC = (
    SHARED
    / "data/matrix/motions/multicontainer_2025/TO_arc_0.015eta_lim_4containers_180_deg.csv"
)
TRAY = REPO / "examples/trays/lab_2025.yaml"
DT = 0.002  # output sample period [s]
REST = 1.5  # rest appended for the prediction [s]


def _rx(a: Any, lib: Any = np) -> Any:
    c, s = lib.cos(a), lib.sin(a)
    if lib is np:
        o, z = np.ones_like(a), np.zeros_like(a)
        return np.stack(
            [
                np.stack([o, z, z], -1),
                np.stack([z, c, -s], -1),
                np.stack([z, s, c], -1),
            ],
            -2,
        )
    return lib.vertcat(
        lib.horzcat(1, 0, 0), lib.horzcat(0, c, -s), lib.horzcat(0, s, c)
    )


def _ry(b: Any, lib: Any = np) -> Any:
    c, s = lib.cos(b), lib.sin(b)
    if lib is np:
        o, z = np.ones_like(b), np.zeros_like(b)
        return np.stack(
            [
                np.stack([c, z, s], -1),
                np.stack([z, o, z], -1),
                np.stack([-s, z, c], -1),
            ],
            -2,
        )
    return lib.vertcat(
        lib.horzcat(c, 0, s), lib.horzcat(0, 1, 0), lib.horzcat(-s, 0, c)
    )


def turned_poses(T0: NDArray[np.float64], ang: NDArray[np.float64]) -> Any:
    """Tray poses ``T0`` turned by ``Rx(alpha) Ry(beta)`` about the TCP, shape (..., 4, 4)."""
    shape = np.broadcast_shapes(T0.shape[:-2], ang.shape[:-1])
    out = np.array(np.broadcast_to(T0, (*shape, 4, 4)))
    out[..., :3, :3] = out[..., :3, :3] @ _rx(ang[..., 0]) @ _ry(ang[..., 1])
    return out


def setup(
    ns: int, na: int, tilt_max: float
) -> tuple[Any, Tray, DesignPath, dict[str, Any]]:
    """The robot, the tray, the path and the tables the OCP interpolates."""
    robot = get_robot("smartsix")
    tray = load_tray(TRAY)
    jt = read_joint_csv(ARC)
    path = DesignPath.from_joints(robot, moving_part(jt.q), tray.flange2tcp)
    s = np.linspace(0.0, 1.0, ns)
    z = np.zeros(ns)
    q0 = path.joints(s, z, z)[0]
    T0 = robot.fk(q0) @ tray.flange2tcp
    a = np.linspace(-tilt_max, tilt_max, na)
    ang = np.stack(np.meshgrid(a, a, indexing="ij"), -1)  # (na, na, 2)
    poses = turned_poses(T0[:, None, None], ang[None])  # (ns, na, na, 4, 4)
    P = np.moveaxis(poses, 0, 2).reshape(na * na, ns, 4, 4)
    Qn = np.broadcast_to(q0, (na * na, ns, 6))
    # dt = 1 s: the table's s-steps are not time steps (no jump test here)
    qt, ok = tilted_joints(robot, tray.flange2tcp, P, np.array(Qn), 1.0)
    if not ok.all():
        msg = f"IK failed on {int((~ok).sum())} tilt rows of the table"
        raise RuntimeError(msg)
    qtab = np.moveaxis(qt.reshape(na, na, ns, 6), 2, 0)  # (ns, na, na, 6)
    return robot, tray, path, {"s": s, "a": a, "q": qtab, "T0": T0}


def build_ocp(
    robot: Any, tray: Tray, tab: dict[str, Any], args: argparse.Namespace
) -> dict[str, Any]:
    """The NLP (casadi Opti) and its functions."""
    import casadi as ca

    s_g, a_g = tab["s"], tab["a"]
    qtab = tab["q"]
    zz = ca.SX.sym("z", 3)  # s, alpha, beta
    if args.joint_model == "table":
        qfun = ca.interpolant(
            "q", "bspline", [s_g, a_g, a_g], qtab.transpose(2, 1, 0, 3).ravel()
        )
        qz = qfun(zz)
    else:
        # per s, q = c0 + c1 a + c2 b + c3 a^2 + c4 a b + c5 b^2 (least squares on
        # the IK table): 1-D splines of s only, far cheaper to differentiate
        A, B = np.meshgrid(a_g, a_g, indexing="ij")
        basis = np.stack([np.ones_like(A), A, B, A * A, A * B, B * B], -1).reshape(
            -1, 6
        )
        coef = np.linalg.lstsq(
            basis,
            qtab.reshape(len(s_g), -1, 6)
            .transpose(1, 0, 2)
            .reshape(basis.shape[0], -1),
            rcond=None,
        )[0]
        fit = (basis @ coef).reshape(-1, len(s_g), 6).transpose(1, 0, 2)
        tab["fit_error_rad"] = float(np.abs(fit - qtab.reshape(len(s_g), -1, 6)).max())
        cfun = ca.interpolant(
            "qc",
            "bspline",
            [s_g],
            coef.reshape(6, len(s_g), 6).transpose(1, 0, 2).ravel(),
        )
        cz = ca.reshape(cfun(zz[0]), 6, 6)  # (joint, basis)
        al, be = zz[1], zz[2]
        bz = ca.vertcat(1, al, be, al * al, al * be, be * be)
        qz = cz @ bz
    T0 = tab["T0"]
    pose12 = np.concatenate([T0[:, :3, 3], T0[:, :3, :3].reshape(-1, 9)], axis=1)
    pfun = ca.interpolant("p", "bspline", [s_g], pose12.ravel())
    zd = ca.SX.sym("zd", 3)
    zdd = ca.SX.sym("zdd", 3)
    qd = ca.jtimes(qz, zz, zd)
    qdd = ca.jtimes(qd, zz, zd) + ca.jtimes(qz, zz, zdd)
    joint = ca.Function("joint", [zz, zd, zdd], [qz, qd, qdd])
    pr = pfun(zz[0])
    p = pr[:3]
    R0 = ca.reshape(pr[3:], 3, 3).T  # row-major rows
    R = R0 @ _rx(zz[1], ca) @ _ry(zz[2], ca)
    a_ax = R[:, 2]
    v = ca.vertcat(-a_ax[1], a_ax[0], 0)
    vx = ca.skew(v)
    Q = ca.SX.eye(3) + vx + (vx @ vx) / (1 + a_ax[2])
    Qv = ca.reshape(Q, 9, 1)
    Qd = ca.reshape(ca.jtimes(Qv, zz, zd), 3, 3)
    Qdd = ca.reshape(
        ca.jtimes(ca.jtimes(Qv, zz, zd), zz, zd) + ca.jtimes(Qv, zz, zdd), 3, 3
    )
    Wm = Q.T @ Qd
    Wdm = Q.T @ Qdd
    W = ca.vertcat(0.5 * (Wm[2, 1] - Wm[1, 2]), 0.5 * (Wm[0, 2] - Wm[2, 0]))
    Wd = ca.vertcat(0.5 * (Wdm[2, 1] - Wdm[1, 2]), 0.5 * (Wdm[0, 2] - Wdm[2, 0]))
    g = 9.81
    forces = []
    params = []
    for tc in tray.containers:
        pv, _ = _params(_spec("multimode"), tc.container)
        params.append(pv)
        g = float(pv[1])
        c = p + R @ ca.DM(tc.position)
        cd = ca.jtimes(c, zz, zd)
        cdd = ca.jtimes(cd, zz, zd) + ca.jtimes(c, zz, zdd)
        forces.append(Q.T @ (cdd + ca.DM([0, 0, g])))
    kin = ca.Function("kin", [zz, zd, zdd], [ca.horzcat(*forces), W, Wd])
    n_modes = int(params[0][0])
    nc = len(tray.containers)
    nsl = 4 * n_modes  # per cup
    nx = 6 + nc * nsl
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", 3)
    F, Wv, Wdv = kin(x[:3], x[3:6], u)
    rhs = [x[3:6], u]
    etas = []
    for k in range(nc):
        pv = params[k]
        xs = x[6 + k * nsl : 6 + (k + 1) * nsl]
        s1, s2, s3 = F[0, k], F[1, k], F[2, k]
        w1, w2, wd1, wd2 = Wv[0], Wv[1], Wdv[0], Wdv[1]
        ww = w1 * w1 + w2 * w2
        out_q, out_v = [], []
        e1, e2 = 0, 0
        for i in range(n_modes):
            w, zeta, H, gam = pv[2 + 4 * i : 6 + 4 * i]
            q1, q2 = xs[2 * i], xs[2 * i + 1]
            v1, v2 = xs[2 * n_modes + 2 * i], xs[2 * n_modes + 2 * i + 1]
            kap = -(w * w / g) * (s3 - ww * H)
            out_q += [v1, v2]
            out_v += [
                -2 * zeta * w * v1 + (kap + w2 * w2) * q1 - w1 * w2 * q2 - H * wd2 - s1,
                -2 * zeta * w * v2 + (kap + w1 * w1) * q2 - w1 * w2 * q1 + H * wd1 - s2,
            ]
            e1 += gam * q1
            e2 += gam * q2
        rhs += [ca.vertcat(*out_q), ca.vertcat(*out_v)]
        etas.append(e1 * e1 + e2 * e2)
    f = ca.Function("f", [x, u], [ca.vertcat(*rhs)])
    eta2 = ca.Function("eta2", [x], [ca.vertcat(*etas)])
    h = ca.SX.sym("h")
    k1 = f(x, u)
    k2 = f(x + h / 2 * k1, u)
    k3 = f(x + h / 2 * k2, u)
    k4 = f(x + h * k3, u)
    step = ca.Function("step", [x, u, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return {
        "joint": joint,
        "step": step,
        "eta2": eta2,
        "nx": nx,
        "nc": nc,
        "n_modes": n_modes,
    }


def smoothstep(tau: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Rest-to-rest 7th-order law on [0, 1]: value, first and second derivative."""
    s = 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7
    sd = 140 * tau**3 - 420 * tau**4 + 420 * tau**5 - 140 * tau**6
    sdd = 420 * tau**2 - 1680 * tau**3 + 2100 * tau**4 - 840 * tau**5
    return s, sd, sdd


def solve(robot: Any, ocp: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Solve the NLP; the optimum's T, node states and controls."""
    import casadi as ca

    N, Nt, ht = args.intervals, args.tail, args.tail_dt
    nx = ocp["nx"]
    opti = ca.Opti()
    X = opti.variable(nx, N + 1 + Nt)
    U = opti.variable(3, N)
    T = opti.variable()
    h = T / N
    vmax = robot.velocity_limits * args.limit_use
    amax = robot.acceleration_limits * args.limit_use
    lim = robot.joint_limits
    eta_max2 = (args.eta_lim_mm - args.margin_mm) ** 2 * 1e-6
    opti.subject_to(X[:, 0] == 0)
    for k in range(N):
        opti.subject_to(X[:, k + 1] == ocp["step"](X[:, k], U[:, k], h))
        for xk in (X[:, k], X[:, k + 1]):
            q, qd, qdd = ocp["joint"](xk[:3], xk[3:6], U[:, k])
            opti.subject_to(opti.bounded(-vmax, qd, vmax))
            opti.subject_to(opti.bounded(-amax, qdd, amax))
            opti.subject_to(opti.bounded(lim[:, 0], q, lim[:, 1]))
    for k in range(N, N + Nt):
        opti.subject_to(X[:, k + 1] == ocp["step"](X[:, k], ca.DM.zeros(3), ht))
    opti.subject_to(X[0, N] == 1)
    opti.subject_to(X[1:6, N] == 0)
    for k in range(1, N + 1 + Nt):
        opti.subject_to(ocp["eta2"](X[:, k]) <= eta_max2)
    opti.subject_to(opti.bounded(-args.tilt_max, X[1:3, :], args.tilt_max))
    opti.subject_to(X[3, :] >= 0)
    opti.subject_to(opti.bounded(1.2, T, 3.0))
    dU = U[:, 1:] - U[:, :-1]
    scale = ca.DM(
        [1.0, 10.0, 10.0]
    )  # s'' ~ 5/s^2, tilt'' ~ 0.5 rad/s^2 ... in one unit
    opti.minimize(T + args.smooth * ca.sumsqr(dU / scale) / N)
    # warm start: the 7th-order law at T0, no tilt, the liquid rolled out
    T0 = args.warm_T
    tau = (np.arange(N + 1) + 0.5) / N
    _, _, sdd = smoothstep(np.clip(tau, 0, 1))
    u0 = np.zeros((3, N))
    u0[0] = sdd[:N] / T0**2
    x0 = np.zeros((nx, N + 1 + Nt))
    for k in range(N + Nt):
        uk = u0[:, k] if k < N else np.zeros(3)
        hk = T0 / N if k < N else ht
        x0[:, k + 1] = ocp["step"](x0[:, k], uk, hk).full().ravel()
    opti.set_initial(X, x0)
    opti.set_initial(U, u0)
    opti.set_initial(T, T0)
    eta0 = np.sqrt(np.max(ocp["eta2"](x0).full())) * 1e3
    print(f"warm start: T {T0:.3f} s, s(T) {x0[0, N]:.4f}, internal peak {eta0:.2f} mm")
    opti.solver(
        "ipopt",
        {"expand": True, "print_time": False},
        {
            "max_iter": args.max_iter,
            "tol": 1e-7,
            "print_level": 3 if args.verbose else 0,
            "sb": "yes",
        },
    )
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        status = "solved"
        getv = sol.value
    except RuntimeError as exc:
        status = f"not solved: {exc}"
        getv = opti.debug.value
    wall = time.perf_counter() - t0
    stats = opti.stats()
    return {
        "T": float(getv(T)),
        "X": np.asarray(getv(X)),
        "U": np.asarray(getv(U)).reshape(3, N),
        "status": status,
        "return_status": stats.get("return_status"),
        "iterations": int(stats.get("iter_count", -1)),
        "wall_s": wall,
        "internal_peak_mm": float(np.sqrt(np.max(ocp["eta2"](getv(X)).full())) * 1e3),
    }


def sample(res: dict[str, Any], N: int) -> tuple[NDArray[np.float64], ...]:
    """Progress and tilt at 2 ms from the controls alone (exact, piecewise quadratic).

    The node states are not used (the shooting defects do not enter): the law is
    integrated from rest at ``s = 0``; its end error is ``res["end_error"]``.
    """
    T, U = res["T"], res["U"]
    h = T / N
    z0 = np.zeros((N + 1, 3))
    v0 = np.zeros((N + 1, 3))
    for k in range(N):
        z0[k + 1] = z0[k] + v0[k] * h + 0.5 * U[:, k] * h * h
        v0[k + 1] = v0[k] + U[:, k] * h
    res["end_error"] = np.concatenate([z0[N] - [1.0, 0.0, 0.0], v0[N]]).tolist()
    n = int(round(T / DT)) + 1
    t = np.linspace(0.0, T, n)
    k = np.minimum((t / h).astype(int), N - 1)
    dt = (t - k * h)[:, None]
    z = z0[k] + v0[k] * dt + 0.5 * U[:, k].T * dt**2
    return t, z[:, 0], z[:, 1:]


def check(
    robot: Any,
    tray: Tray,
    path: DesignPath,
    t: NDArray[np.float64],
    s: NDArray[np.float64],
    ang: NDArray[np.float64],
    out: Path,
) -> dict[str, Any]:
    """Turn, IK, write, read back and re-predict with sloshlab; the figures."""
    z = np.zeros_like(s)
    q0 = path.joints(np.clip(s, 0.0, 1.0), z, z)[0]
    T0 = robot.fk(q0) @ tray.flange2tcp
    poses = turned_poses(T0, ang)
    q, ok = tilted_joints(robot, tray.flange2tcp, poses[None], q0[None], DT)
    tcp = robot.fk(q[0]) @ tray.flange2tcp
    path_err = float(np.linalg.norm(tcp[:, :3, 3] - T0[:, :3, 3], axis=1).max())
    out.mkdir(parents=True, exist_ok=True)
    f = write_joint_csv(out / "joints.csv", t, q[0])
    jt = read_joint_csv(f)
    rep = check_joint_trajectory(
        robot, jt.t, jt.q, safety_factor=1.0, acceleration="fail"
    )
    qq = np.vstack([jt.q, np.repeat(jt.q[-1:], int(round(REST / DT)), axis=0)])
    tt = np.arange(qq.shape[0]) * DT
    ms = tray_motions_batch(tt, (robot.fk(qq) @ tray.flange2tcp)[None], tray)
    peaks = {m: predict_trays(ms, tray, m)[0].peaks * 1e3 for m in ("multimode", "P6D")}
    # the liquid ranges of `--sweep` (omega +- 5 %, zeta x {0.5, 2}, fill +- 5 %; the
    # 26 off-nominal points of the grid), multimode
    per = [RobustRanges().variants(c.container, full=True) for c in tray.containers]
    sweep = []
    for k in range(len(per[0])):
        label = per[0][k][0]
        if label == "nominal":
            continue
        cs = [per[i][k][1] for i in range(len(per))]
        pk = predict_trays(ms, tray, "multimode", containers=cs)[0].peaks * 1e3
        sweep.append((label, float(pk.max())))
    assert rep.max_accel is not None and rep.accel_limit is not None
    return {
        "ik_ok": bool(ok[0]),
        "tcp_off_path_mm": path_err * 1e3,
        "check_ok": bool(rep.ok),
        "failures": rep.failures,
        "speed_use": (rep.max_speed / rep.speed_limit).tolist(),
        "accel_use": (rep.max_accel / rep.accel_limit).tolist(),
        "peaks_mm": {m: v.tolist() for m, v in peaks.items()},
        "sweep_multimode_over_15mm": sum(v > 15.0 for _, v in sweep),
        "sweep_variants": len(sweep),
        "sweep_worst": max(sweep, key=lambda r: r[1]),
        "max_tilt_deg": float(
            np.degrees(np.arccos(np.clip(poses[:, 2, 2], -1, 1))).max()
        ),
    }


def main() -> None:
    """Solve, check with sloshlab, print and write the figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("-o", "--out", type=Path, default=Path("/tmp/issue13_casadi"))
    ap.add_argument("--intervals", type=int, default=60)
    ap.add_argument("--tail", type=int, default=25, help="rest intervals after T")
    ap.add_argument("--tail-dt", type=float, default=0.02, help="their length [s]")
    ap.add_argument("--eta-lim-mm", type=float, default=15.0)
    ap.add_argument("--margin-mm", type=float, default=1.0)
    ap.add_argument("--limit-use", type=float, default=0.98, help="of v_max, a_max")
    ap.add_argument("--tilt-max", type=float, default=0.35, help="[rad], table range")
    ap.add_argument("--table-s", type=int, default=200)
    ap.add_argument("--table-tilt", type=int, default=9)
    ap.add_argument("--smooth", type=float, default=1e-4)
    ap.add_argument("--warm-T", type=float, default=1.9)
    ap.add_argument("--max-iter", type=int, default=400)
    ap.add_argument(
        "--joint-model", default="quadratic", choices=["quadratic", "table"]
    )
    ap.add_argument("--check-only", type=Path, default=None, help="solution.npz")
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    robot, tray, path, tab = setup(args.table_s, args.table_tilt, args.tilt_max)
    ocp = build_ocp(robot, tray, tab, args)
    print(
        f"joint model {args.joint_model}: fit error {tab.get('fit_error_rad', 0.0):.2e} rad"
    )
    t_build = time.perf_counter() - t0
    if args.check_only is not None:
        d = np.load(args.check_only)
        res = {"T": float(d["T"]), "X": d["X"], "U": d["U"], "status": "loaded"}
        res.update(return_status=None, iterations=0, wall_s=0.0)
        res["internal_peak_mm"] = float(
            np.sqrt(np.max(ocp["eta2"](d["X"]).full())) * 1e3
        )
    else:
        res = solve(robot, ocp, args)
    t, s, ang = sample(res, args.intervals)
    chk = check(robot, tray, path, t, s, ang, args.out)
    summary = {
        "duration_s": res["T"],
        "status": res["status"],
        "return_status": res["return_status"],
        "ipopt_iterations": res["iterations"],
        "ipopt_wall_s": res["wall_s"],
        "setup_wall_s": t_build,
        "internal_peak_mm": res["internal_peak_mm"],
        **chk,
        "args": {
            k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
        },
    }
    summary["end_error"] = res["end_error"]
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    np.savez(args.out / "solution.npz", T=res["T"], X=res["X"], U=res["U"])
    print(
        f"T {res['T']:.3f} s ({res['return_status']}, {res['iterations']} iterations, "
        f"IPOPT {res['wall_s']:.1f} s wall, set-up {t_build:.1f} s)"
    )
    print(f"internal model peak {res['internal_peak_mm']:.2f} mm")
    for m, pk in chk["peaks_mm"].items():
        print(f"sloshlab {m:9s} peaks [mm]: {np.round(pk, 2).tolist()}")
    print(
        f"liquid sweep (multimode): {chk['sweep_multimode_over_15mm']} of "
        f"{chk['sweep_variants']} over 15 mm, worst {chk['sweep_worst']}"
    )
    print(f"speed use  {np.round(chk['speed_use'], 3).tolist()}")
    print(f"accel use  {np.round(chk['accel_use'], 3).tolist()}")
    print(
        f"check_joint_trajectory ok: {chk['check_ok']} {chk['failures']}; "
        f"IK ok: {chk['ik_ok']}; max tilt {chk['max_tilt_deg']:.1f} deg; TCP off the "
        f"path {chk['tcp_off_path_mm']:.2e} mm; law end error {res['end_error']}"
    )


if __name__ == "__main__":
    main()
