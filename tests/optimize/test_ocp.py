"""The optimal-control law (``shape="ocp"``) and the rigid-body bound, checked independently."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.design import DesignOptions, DesignPath, optimize_motion
from sloshlab.design.ocp import KnotLaw, knot_law_from_profile, rigid_body_bound
from sloshlab.design.optimize import Candidate
from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot
from sloshlab.robots.checks import check_joint_trajectory
from sloshlab.sloshing import motion_from_ee, predict
from sloshlab.sloshing.tray import Tray
from tests.optimize.conftest import ONE_CUP_DQ, Q_START

DQ = ONE_CUP_DQ
DT = 0.002


def _bang_coast_bang(v: np.ndarray, a: np.ndarray) -> float:
    """Time-optimal rest-to-rest time of a straight joint line (closed form)."""
    moving = np.abs(DQ) > 0
    vu = float((v[moving] / np.abs(DQ[moving])).min())
    au = float((a[moving] / np.abs(DQ[moving])).min())
    if vu**2 / au <= 1.0:
        return 1.0 / vu + vu / au
    return 2.0 * math.sqrt(1.0 / au)


def test_rigid_body_bound_is_the_closed_form_time_optimum(
    one_cup: tuple[DesignPath, Tray],
) -> None:
    path, _ = one_cup
    robot = path.robot
    assert robot.acceleration_limits is not None
    for opts in (DesignOptions(), DesignOptions(speed_factor=2.0, accel_factor=0.5)):
        law = rigid_body_bound(path, opts, n_knots=30)
        exact = _bang_coast_bang(
            robot.velocity_limits / opts.speed_factor,
            robot.acceleration_limits * opts.accel_factor,
        )
        # never below the true optimum (up to one sample), at most 3 % above it
        assert law.duration(DT) >= exact - DT
        assert law.duration(DT) <= 1.03 * exact
        s, sd, sdd = law.profile(DT)
        q, qd, qdd = path.joints(s, sd, sdd)
        t = np.arange(s.shape[0]) * DT
        if opts.speed_factor == 1.0:
            # the independent finite-difference checker agrees
            rep = check_joint_trajectory(
                robot, t, q, safety_factor=1.0, acceleration="fail"
            )
            assert rep.ok, rep.failures
        vr = np.abs(qd) / (robot.velocity_limits / opts.speed_factor)
        ar = np.abs(qdd) / (robot.acceleration_limits * opts.accel_factor)
        assert vr.max() <= 1.0 and ar.max() <= 1.0
        # and it uses them: the limits are active
        assert max(vr.max(), ar.max()) > 0.99


@given(
    b=st.lists(st.floats(0.05, 20.0), min_size=2, max_size=12),
)
@settings(max_examples=40, deadline=None)
def test_every_knot_law_is_rest_to_rest_monotone_and_consistent(b: list[float]) -> None:
    knots = tuple(float(x) for x in np.linspace(0.0, 1.0, len(b) + 2))
    law = KnotLaw(knots, (0.0, *b, 0.0))
    s, sd, sdd = law.profile(DT)
    assert np.isfinite(s).all() and np.isfinite(sd).all() and np.isfinite(sdd).all()
    assert s[0] == 0.0 and s[-1] == 1.0 and sd[0] == 0.0 and sd[-1] == 0.0
    assert (np.diff(s) >= -1e-12).all() and (sd >= 0).all()
    assert law.total <= law.duration(DT) < law.total + DT + 1e-12
    # s is the integral of s_dot (trapezoid rule on the samples, independent of the
    # closed form), and s_dot^2 at the knots is b
    integral = np.concatenate([[0.0], np.cumsum((sd[1:] + sd[:-1]) / 2 * DT)])
    assert np.abs(integral - s).max() < 2e-2 * max(1.0, float(sd.max()) * DT * 50)
    # at each knot time (the cumulative segment durations) the speed is sqrt(b), to
    # within one sample of the constant path acceleration
    tk = np.concatenate([[0.0], np.cumsum(law.durations)])
    k = np.minimum(np.round(tk / DT).astype(int), s.shape[0] - 1)
    tol = float(np.abs(sdd).max()) * DT * 0.5 + 1e-9
    assert (np.abs(sd[k[:-1]] - np.sqrt(law.b[:-1])) <= tol).all()
    # scaling b by lam divides the duration by sqrt(lam)
    assert law.scaled(4.0).total == pytest.approx(law.total / 2.0, rel=1e-12)


def test_knot_law_from_an_fir_profile_keeps_its_speed() -> None:
    s, sd, _ = Candidate((0.6, 0.2, 0.1)).profile(DT)
    law = knot_law_from_profile(s, sd, np.linspace(0.0, 1.0, 41))
    # the same top speed; a little shorter than the FIR law's 0.9 s, since a
    # piecewise-linear s_dot^2 starts and stops with constant, not ramped,
    # acceleration
    assert np.sqrt(max(law.b)) == pytest.approx(sd.max(), rel=0.01)
    assert 0.85 * 0.9 < law.total < 0.9


def _independent_peak(
    path: DesignPath, q: np.ndarray, tray: Tray, settle: float
) -> float:
    """Peak from the written joints: FK -> container pose -> motion_from_ee -> predict."""
    qq = np.vstack([q, np.repeat(q[-1:], int(round(settle / DT)), axis=0)])
    t = np.arange(qq.shape[0]) * DT
    tcp = path.robot.fk(qq) @ tray.flange2tcp @ tray.containers[0].offset
    return predict(motion_from_ee(t, tcp), tray.containers[0].container, "L2").peak


OPTS = DesignOptions(
    model="L2",
    check_models=(),
    eta_lim=0.004,
    margin=0.0002,
    shape="ocp",
    settle=0.6,
    ocp_knots=8,
    ocp_iterations=40,
)


def test_ocp_optimum_holds_independently_and_beats_the_thesis_law(
    one_cup: tuple[DesignPath, Tray],
) -> None:
    path, tray = one_cup
    res = optimize_motion(path, tray, OPTS)
    assert isinstance(res.candidate, KnotLaw)
    bound = OPTS.eta_lim - OPTS.margin
    peak = _independent_peak(path, res.q, tray, OPTS.settle)
    np.testing.assert_allclose(peak, res.predictions["L2"].peaks[0], rtol=0, atol=1e-9)
    assert peak <= bound
    rep = check_joint_trajectory(
        path.robot, res.t, res.q, safety_factor=1.0, acceleration="fail"
    )
    assert rep.ok, rep.failures
    assert res.baseline is not None and res.rigid_body_bound is not None
    assert res.rigid_body_bound <= res.duration <= res.baseline[1].duration + 1e-9
    assert res.kinematic_bound == res.rigid_body_bound
    # a 2 % faster version of the same law breaks the sloshing limit: it is active
    from sloshlab.design import evaluate_candidates

    faster = res.candidate.scaled(1.02**2)
    ev = evaluate_candidates(path, tray, [faster], OPTS)[0]
    assert not ev.feasible


def test_with_a_loose_limit_the_ocp_law_is_the_rigid_body_bound(
    one_cup: tuple[DesignPath, Tray],
) -> None:
    path, tray = one_cup
    res = optimize_motion(path, tray, replace(OPTS, eta_lim=0.2), baseline=False)
    assert res.rigid_body_bound is not None
    assert res.duration == pytest.approx(res.rigid_body_bound, abs=2 * DT)


def test_bad_ocp_options_raise_config_errors() -> None:
    with pytest.raises(ConfigError, match="ocp_knots must be >= 4"):
        DesignOptions(shape="ocp", ocp_knots=2)
    with pytest.raises(ConfigError, match="ocp_fd_step must be in"):
        DesignOptions(shape="ocp", ocp_fd_step=0.0)


def test_lab_arc_ocp_duration_is_pinned_and_holds_under_multimode(
    matrix_dir: Path,
) -> None:
    """The lab's arc problem with the default OCP (20 knots, 2 x 250 COBYLA calls).

    Measured 2.020 s (docs/notes/issue-13.md); the lab's motion is 1.842 s, and it
    exceeds 15 mm under multimode. Peaks are re-predicted from the written joints.
    """
    from sloshlab.design.report import moving_part
    from sloshlab.sloshing.tray import lab_tray_2025, tray_motions_batch
    from sloshlab.trajectory.io import read_joint_csv

    name = "TO_arc_0.015eta_lim_4containers_180_deg"
    jt = read_joint_csv(matrix_dir / "motions" / "multicontainer_2025" / f"{name}.csv")
    robot = get_robot("smartsix")
    tray = lab_tray_2025()
    path = DesignPath.from_joints(robot, moving_part(jt.q), tray.flange2tcp)
    opts = DesignOptions(shape="ocp")
    res = optimize_motion(path, tray, opts, baseline=False)
    assert res.duration <= 2.05
    assert res.rigid_body_bound is not None
    assert 1.40 <= res.rigid_body_bound <= 1.52
    # independent re-prediction from the written joints, multimode and NL2
    from sloshlab.sloshing.tray import predict_trays

    q = np.vstack([res.q, np.repeat(res.q[-1:], int(round(opts.settle / DT)), axis=0)])
    t = np.arange(q.shape[0]) * DT
    ms = tray_motions_batch(t, (robot.fk(q) @ tray.flange2tcp)[None], tray)
    for model in ("multimode", "NL2"):
        peaks = predict_trays(ms, tray, model)[0].peaks
        assert peaks.max() <= 0.015 - opts.margin + 1e-6, (model, peaks)
    rep = check_joint_trajectory(robot, res.t, res.q, safety_factor=1.0)
    assert rep.ok, rep.failures


def test_cli_shape_ocp_writes_the_knot_law_and_the_rigid_body_bound(
    tmp_path: Path,
) -> None:
    import json

    from sloshlab.cli.main import main
    from sloshlab.trajectory.io import read_joint_csv

    u = np.linspace(0.0, 1.0, 150)[:, None]
    q = Q_START + u * np.array([-0.6, 0.0, 0.0, 0.0, 0.0, -0.1])
    f = tmp_path / "path_joint.csv"
    np.savetxt(f, q, delimiter=";")
    out = tmp_path / "out"
    args = ["optimize", str(f), "--joints", "--model", "L2", "--check-model", "none"]
    args += ["--radius-m", "0.035", "--fill-height-m", "0.049", "--eta-lim-mm", "3"]
    args += ["--shape", "ocp", "--ocp-knots", "6", "--ocp-iterations", "20"]
    assert main([*args, "--settle-s", "0.6", "-o", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["law"]["shape"] == "ocp" and len(s["law"]["ocp_knots_s"]) == 7
    b = s["law"]["ocp_sdot_squared_1_s2"]
    assert b[0] == 0.0 and b[-1] == 0.0 and min(b[1:-1]) > 0.0
    assert s["rigid_body_bound_s"] <= s["duration_s"] <= s["unshaped_duration_s"] + 1e-9
    assert s["containers"][0]["peak_pred_mm"] <= 3.0 - 0.5 + 1e-9
    jt = read_joint_csv(out / "joints.csv")
    assert jt.t[-1] == pytest.approx(s["duration_s"])
    assert "rigid-body bound of this path" in (out / "report.md").read_text()
