"""Outputs of an optimised motion: CSV files, ``summary.json`` and ``report.md``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.design.ocp import KnotLaw
from sloshlab.design.optimize import DesignOptions, DesignPath, DesignResult
from sloshlab.design.shooting import ShootingLaw
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.robots.model import RobotModel
from sloshlab.sloshing.tray import Tray, predict_trays, tray_motions_batch

__all__ = ["moving_part", "reference_peaks", "write_outputs"]


def moving_part(q: npt.ArrayLike, *, tol: float = 1e-12) -> NDArray[np.float64]:
    """Drop the rest rows before and after a motion, keeping one at each end.

    Parameters
    ----------
    q : array-like, shape (n, 6)
        Joint samples [rad].

    Returns
    -------
    ndarray, shape (m, 6)
    """
    qa = np.asarray(q, dtype=np.float64)
    moving = np.abs(np.diff(qa, axis=0)).max(axis=1) > tol
    if not moving.any():
        return qa
    k0 = int(np.argmax(moving))
    k1 = qa.shape[0] - 1 - int(np.argmax(moving[::-1]))
    return qa[k0 : k1 + 1]


def _kin_ratios(
    robot: RobotModel, q: NDArray[np.float64], dt: float, opts: DesignOptions
) -> tuple[float, float]:
    qd = np.gradient(q, dt, axis=0)
    qdd = np.gradient(qd, dt, axis=0)
    vr = float((np.abs(qd) / (robot.velocity_limits / opts.speed_factor)).max())
    ar = (
        float((np.abs(qdd) / (robot.acceleration_limits * opts.accel_factor)).max())
        if robot.acceleration_limits is not None
        else 0.0
    )
    return vr, ar


def reference_peaks(
    robot: RobotModel,
    joints: JointTrajectory,
    tray: Tray,
    opts: DesignOptions,
    *,
    name: str = "reference",
) -> dict[str, Any]:
    """Duration, kinematic use and predicted peaks of a given joint motion (e.g. the lab's).

    Returns
    -------
    dict
        ``file``, ``duration_s``, ``speed_ratio``, ``accel_ratio`` (as the optimiser
        counts them) and ``peaks_mm`` per model (list per container).
    """
    dt = opts.dt
    q = moving_part(joints.q)
    n_settle = int(round(opts.settle / dt))
    qq = np.vstack([q, np.repeat(q[-1:], n_settle, axis=0)])
    t = np.arange(qq.shape[0]) * dt
    tcp = robot.fk(qq) @ tray.flange2tcp
    ms = tray_motions_batch(t, tcp[None], tray)
    peaks = {
        m: [float(x) * 1e3 for x in predict_trays(ms, tray, m)[0].peaks]
        for m in opts.models
    }
    vr, ar = _kin_ratios(robot, q, dt, opts)
    return {
        "file": name,
        "duration_s": (q.shape[0] - 1) * dt,
        "speed_ratio": vr,
        "accel_ratio": ar,
        "peaks_mm": peaks,
    }


def _relative_pose(tcp2world: NDArray[np.float64]) -> NDArray[np.float64]:
    from sloshlab.frames import quat_from_matrix

    R0 = tcp2world[0, :3, :3]
    p = tcp2world[:, :3, 3] - tcp2world[0, :3, 3]
    R = (
        np.swapaxes(np.broadcast_to(R0, tcp2world[:, :3, :3].shape), -1, -2)
        @ tcp2world[:, :3, :3]
    )
    quat = quat_from_matrix(R)
    quat = np.where(quat[:, 3:4] < 0, -quat, quat)
    return np.asarray(np.column_stack([p, quat]), dtype=np.float64)


def write_outputs(
    out: str | Path,
    result: DesignResult,
    path: DesignPath,
    tray: Tray,
    *,
    sweep: list[dict[str, Any]] | None = None,
    references: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``ee.csv``, ``joints.csv``, ``eta.csv``, ``summary.json`` and ``report.md``.

    The EE file is in the lab's relative layout (``;``, no header: t, x, y, z, qx,
    qy, qz, qw relative to the start TCP pose). ``eta.csv`` has a header ``t`` [s]
    and ``eta_<container>`` [m] predicted with the optimisation model.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    from sloshlab.frames import invert_transforms
    from sloshlab.robots.path import solve_path
    from sloshlab.trajectory.io import write_ee_csv, write_joint_csv

    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    opts = result.options
    write_ee_csv(
        d / "ee.csv", result.t, _relative_pose(result.tcp2world), layout="thesis"
    )
    write_joint_csv(d / "joints.csv", result.t, result.q)
    pred = result.predictions[opts.model]
    header = ",".join(["t", *(f"eta_{n}" for n in pred.names)])
    np.savetxt(
        d / "eta.csv",
        np.column_stack([pred.t, pred.eta]),
        delimiter=",",
        header=header,
        comments="",
        fmt="%.9g",
    )
    # independent check: IK of the written TCP path follows the same joints
    jp = solve_path(
        path.robot,
        result.tcp2world @ invert_transforms(path.flange2tcp),
        result.q[0],
        t=result.t,
    )
    ik_dev = float(np.abs(jp.q - result.q).max())
    containers = []
    for i, name in enumerate(pred.names):
        containers.append(
            {
                "name": name,
                "peak_pred_mm": float(pred.peaks[i]) * 1e3,
                "eta_lim_mm": float(result.eta_lim[i]) * 1e3,
                "peaks_mm_by_model": {
                    m: float(p.peaks[i]) * 1e3 for m, p in result.predictions.items()
                },
                "eta_over_lim_by_model": {
                    m: float(p.peaks[i] / result.eta_lim[i])
                    for m, p in result.predictions.items()
                },
            }
        )
    robot = path.robot
    speed_use = np.abs(result.qd).max(axis=0) / (
        robot.velocity_limits / opts.speed_factor
    )
    accel_use = (
        np.abs(result.qdd).max(axis=0) / (robot.acceleration_limits * opts.accel_factor)
        if robot.acceleration_limits is not None
        else None
    )
    base = result.baseline
    cand = result.candidate
    law: dict[str, Any]
    from sloshlab.design.spline import SplineLaw

    if isinstance(cand, SplineLaw):
        law = {
            "shape": opts.shape,
            "spline_duration_s": cand.total_time,
            "spline_coefficients": [float(x) for x in cand.coefficients()],
        }
    elif isinstance(cand, ShootingLaw):
        u = np.asarray(cand.controls)
        rep = result.solver
        law = {
            "shape": opts.shape,
            "solver": "ipopt",
            # piecewise-constant s'' [1/s^2] (and alpha'', beta'' [rad/s^2]) on
            # equal intervals of the duration
            "intervals": int(u.shape[0]),
            "law_duration_s": cand.total,
            "s_ddot_1_s2": [float(x) for x in u[:, 0]],
            "tilt_ddot_rad_s2": None if u.shape[1] < 3 else u[:, 1:3].tolist(),
            "ipopt": None
            if rep is None
            else {
                "rounds": rep.rounds,
                "wall_s": rep.wall_s,
                "table_fit_error_rad": rep.table_fit_error_rad,
            },
        }
    elif isinstance(cand, KnotLaw):
        law = {
            "shape": opts.shape,
            "ocp_knots_s": list(cand.knots),
            "ocp_sdot_squared_1_s2": list(cand.b),
        }
    else:
        law = {
            "fir_durations_s": list(cand.durations),
            "exp_filter_omega_rad_s": cand.filter_omega,
            "exp_filter_zeta": cand.filter_zeta if cand.filter_omega else None,
            "shape": opts.shape,
            "speed_steps": None if cand.steps is None else list(cand.steps),
        }
    summary: dict[str, Any] = {
        "duration_s": result.duration,
        "model": opts.model,
        "check_models": list(opts.check_models),
        "margin_mm": opts.margin * 1e3,
        "containers": containers,
        "law": law,
        "kinematics": {
            "speed_ratio": result.evaluation.speed_ratio,
            "accel_ratio": result.evaluation.accel_ratio,
            "speed_factor": opts.speed_factor,
            "accel_limits": opts.accel_limits,
            "accel_factor": opts.accel_factor,
            "ik_continuous": True,
            "ik_max_joint_deviation_rad": ik_dev,
            "speed_use_per_joint": [float(x) for x in speed_use],
            "accel_use_per_joint": None
            if accel_use is None
            else [float(x) for x in accel_use],
        },
        "unshaped_duration_s": None if base is None else base[1].duration,
        "kinematic_bound_s": result.kinematic_bound,
        "rigid_body_bound_s": result.rigid_body_bound,
        "n_evaluations": result.n_evaluations,
        "wall_time_s": result.wall_time,
        "robust_in_constraint": opts.robust is not None,
        "tilt": None,
    }
    if opts.tilt is not None:
        from sloshlab.design.tilt import compensation_point

        ang = result.tilt_angle
        k_opt = getattr(cand, "tilt_factor", None)
        summary["tilt"] = {
            "factor": opts.tilt if k_opt is None else k_opt,
            "factor_optimised": opts.tilt_free or opts.tilt_knots > 0,
            # k(s): cubic B-spline coefficients over the progress (--tilt-knots);
            # then "factor" is its start value
            "factor_profile": None
            if (prof := getattr(cand, "tilt_profile", None)) is None
            else [float(x) for x in prof],
            "smoothing_s": opts.tilt_smoothing,
            "compensation_point_tray_m": [float(x) for x in compensation_point(tray)],
            "max_tilt_deg": None
            if ang is None
            else float(np.degrees(np.abs(ang).max())),
            "rigid_body_bound_with_tilt_s": result.rigid_body_bound_tilt,
        }
    summary["orientation"] = None
    if opts.orientation == "free":
        ang = result.tilt_angle
        co = getattr(cand, "orientation", None)
        summary["orientation"] = {
            "mode": "free",
            # what was free: two tilt angles about the tray's own x and y axes,
            # clamped cubic B-splines of the progress, zero at both ends
            "knots_per_axis": None
            if isinstance(cand, ShootingLaw)
            else opts.orientation_knots,
            # ocp_solver="ipopt": the angles are free functions of time instead
            "solver": opts.ocp_solver,
            "pivot": opts.orientation_pivot,
            "bound_deg": float(np.degrees(opts.orientation_bound)),
            "coefficients_deg": None
            if co is None
            else {
                "about_x": [float(np.degrees(x)) for x in co[: len(co) // 2]],
                "about_y": [float(np.degrees(x)) for x in co[len(co) // 2 :]],
            },
            "max_tilt_deg": None
            if ang is None
            else float(np.degrees(np.abs(ang).max())),
            "rigid_body_bound_free_orientation_s": result.rigid_body_bound_tilt,
        }
    if sweep is not None:
        summary["robustness_sweep"] = {
            "n_variants": len(sweep),
            "all_ok": all(r["ok"] for r in sweep),
            "worst_margin_mm": min(r["worst_margin_m"] for r in sweep) * 1e3,
            "rows": sweep,
        }
    if references:
        summary["references"] = references
    (d / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    (d / "report.md").write_text(_report(summary), encoding="utf-8")
    return summary


def _bound_clause(what: str, bound: float | None, dur: float) -> str:
    """Return ``"; rigid-body bound with WHAT: ..."`` for a report line ("" without)."""
    if bound is None:
        return ""
    return (
        f"; rigid-body bound with {what}: {bound:.3f} s (optimum is "
        f"{100 * (dur / bound - 1):.1f} % above)"
    )


def _report(s: dict[str, Any]) -> str:
    lines = ["# sloshlab optimize report", ""]
    dur = s["duration_s"]
    lines.append(
        f"* duration: **{dur:.3f} s** (model {s['model']}, checks {', '.join(s['check_models']) or 'none'}, margin {s['margin_mm']:.2f} mm)"
    )
    if s["unshaped_duration_s"] is not None:
        u = s["unshaped_duration_s"]
        lines.append(
            f"* unshaped thesis law (T/2, T/4, T/4) under the same constraints: {u:.3f} s ({100 * (1 - dur / u):.1f} % shorter)"
        )
    lines.append(
        f"* kinematic bound of the law family (joint limits only): {s['kinematic_bound_s']:.3f} s (optimum is {100 * (dur / s['kinematic_bound_s'] - 1):.1f} % above)"
    )
    if s.get("rigid_body_bound_s") is not None:
        rb = s["rigid_body_bound_s"]
        lines.append(
            f"* rigid-body bound of this path (time-optimal free-form law, joint limits only): {rb:.3f} s (optimum is {100 * (dur / rb - 1):.1f} % above)"
        )
    tl = s.get("tilt")
    if tl is not None:
        rbt = tl["rigid_body_bound_with_tilt_s"]
        lines.append(
            f"* tilt compensation: factor {tl['factor']:g}, smoothing {tl['smoothing_s']:g} s, max tilt {tl['max_tilt_deg']:.2f} deg"
            + _bound_clause("this tilt", rbt, dur)
        )
    ori = s.get("orientation")
    if ori is not None:
        rbo = ori["rigid_body_bound_free_orientation_s"]
        what = (
            f"{ori['knots_per_axis']} coefficients per axis"
            if ori["knots_per_axis"] is not None
            else "tilt free in time (IPOPT)"
        )
        lines.append(
            f"* free orientation: {what}, pivot {ori['pivot']}, max tilt {ori['max_tilt_deg']:.2f} deg"
            + _bound_clause("the orientation free", rbo, dur)
        )
    ip = s["law"].get("ipopt")
    if ip is not None:
        rounds = "; ".join(
            f"{r['return_status']} after {r['iterations']} iterations, {r['duration_s']:.3f} s, check margin {r['check_margin']:.4f}"
            for r in ip["rounds"]
        )
        lines.append(
            f"* IPOPT (multiple shooting, {s['law']['intervals']} intervals, multimode inside, every round checked by sloshlab): {rounds}; {ip['wall_s']:.1f} s"
        )
    refs = s.get("references", {})
    if "compare" in refs:
        c = refs["compare"]
        lines.append(
            f"* reference motion {c['file']}: {c['duration_s']:.3f} s ({100 * (1 - dur / c['duration_s']):.1f} % shorter); speed use {c['speed_ratio']:.2f}, accel use {c['accel_ratio']:.2f}"
        )
    if "bound" in refs:
        b = refs["bound"]
        lines.append(
            f"* rigid-body bound {b['file']}: {b['duration_s']:.3f} s (optimum is {100 * (dur / b['duration_s'] - 1):.1f} % above)"
        )
    k = s["kinematics"]
    lines.append(
        f"* joint speed use {k['speed_ratio']:.3f} of v_max/{k['speed_factor']:g}, acceleration use {k['accel_ratio']:.3f}; IK of the written path deviates {k['ik_max_joint_deviation_rad']:.2e} rad"
    )
    lines.append(
        "* per joint q1..q6: speed use "
        + ", ".join(f"{x:.2f}" for x in k["speed_use_per_joint"])
        + (
            "; acceleration use "
            + ", ".join(f"{x:.2f}" for x in k["accel_use_per_joint"])
            if k["accel_use_per_joint"] is not None
            else ""
        )
    )
    lines += [
        "",
        "| container | eta_lim [mm] | "
        + " | ".join(f"{m} [mm]" for m in s["containers"][0]["peaks_mm_by_model"])
        + " |",
    ]
    lines.append("|---|---|" + "---|" * len(s["containers"][0]["peaks_mm_by_model"]))
    for c in s["containers"]:
        vals = " | ".join(
            f"{v:.2f} ({r:.2f} eta_lim)"
            for v, r in zip(
                c["peaks_mm_by_model"].values(),
                c["eta_over_lim_by_model"].values(),
                strict=True,
            )
        )
        lines.append(f"| {c['name']} | {c['eta_lim_mm']:.1f} | {vals} |")
    if "compare" in refs:
        lines += ["", "Reference motion, predicted peaks [mm]:", ""]
        for m, pk in refs["compare"]["peaks_mm"].items():
            lines.append(f"* {m}: " + ", ".join(f"{x:.2f}" for x in pk))
    if "robustness_sweep" in s:
        r = s["robustness_sweep"]
        lines += [
            "",
            f"Robustness sweep ({r['n_variants']} model/variant runs): all within eta_lim: {r['all_ok']}; worst margin {r['worst_margin_mm']:.2f} mm",
        ]
    return "\n".join(lines) + "\n"
