"""Free tray orientation (``design/orientation.py``, ``orientation="free"``)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.design import DesignOptions, DesignPath
from sloshlab.design.ocp import KnotLaw, rigid_body_bound
from sloshlab.design.optimize import (
    _compensated_warm_start,
    _Counter,
    _realise,
    evaluate_candidates,
    optimize_motion,
)
from sloshlab.design.orientation import (
    orientation_angles,
    orientation_fit,
    oriented_poses,
)
from sloshlab.design.spline import SplineLaw
from sloshlab.design.tilt import compensation_point
from sloshlab.errors import ConfigError
from sloshlab.frames import rot_x, rot_y, rot_z
from sloshlab.robots.checks import check_joint_trajectory
from sloshlab.sloshing.tray import lab_tray_2025
from tests.optimize.conftest import run_optimize

coef = st.lists(st.floats(-0.4, 0.4), min_size=2, max_size=12).filter(
    lambda c: len(c) % 2 == 0
)


@settings(deadline=None)
@given(c=coef, s=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20))
def test_the_angles_are_zero_at_the_ends_and_stay_in_the_coefficients_hull(
    c: list[float], s: list[float]
) -> None:
    a = orientation_angles(c, np.asarray(s))
    assert a.shape == (len(s), 2)
    ends = orientation_angles(c, np.array([0.0, 1.0]))
    np.testing.assert_allclose(ends, 0.0, atol=1e-15)
    half = len(c) // 2
    for k, part in enumerate((c[:half], c[half:])):
        lo, hi = min(0.0, *part), max(0.0, *part)
        assert bool((a[:, k] >= lo - 1e-12).all() and (a[:, k] <= hi + 1e-12).all())


@settings(deadline=None)
@given(
    alpha=st.floats(-0.5, 0.5),
    beta=st.floats(-0.5, 0.5),
    yaw=st.floats(-math.pi, math.pi),
    pivot=st.tuples(*[st.floats(-0.3, 0.3)] * 3),
)
def test_the_turned_pose_keeps_the_pivot_and_tilts_the_axis_by_the_angle_norm(
    alpha: float, beta: float, yaw: float, pivot: tuple[float, float, float]
) -> None:
    """An upright, yawed tray: tilting about its own x and y keeps the pivot in place."""
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw)
    T[:3, 3] = (0.4, -0.2, 0.9)
    c = np.asarray(pivot)
    out, tilt = oriented_poses(T[None], np.array([[alpha, beta]]), c)
    np.testing.assert_allclose(
        out[0, :3, 3] + out[0, :3, :3] @ c, T[:3, 3] + T[:3, :3] @ c, atol=1e-12
    )
    # the axis (tray z) leans by |(alpha, beta)|: a rotation vector about a
    # horizontal axis of the tray
    z = out[0, :3, 2]
    assert float(tilt[0]) == pytest.approx(math.hypot(alpha, beta), abs=1e-9)
    assert math.acos(min(1.0, float(z[2]))) == pytest.approx(float(tilt[0]), abs=1e-7)
    # small angles: about tray x by alpha, then about tray y by beta
    if abs(alpha) < 1e-3 and abs(beta) < 1e-3:
        want = rot_z(yaw) @ rot_x(alpha) @ rot_y(beta)
        np.testing.assert_allclose(out[0, :3, :3], want, atol=1e-5)


def test_the_fit_recovers_the_coefficients_of_a_turned_motion() -> None:
    s = np.linspace(0.0, 1.0, 400)
    T = np.repeat(np.eye(4)[None], s.shape[0], axis=0)
    T[:, :3, :3] = rot_z(3.0 * s)
    c = np.array([0.1, -0.2, 0.15, 0.05, 0.3, -0.1])
    Tt, _ = oriented_poses(T, orientation_angles(c, s), np.zeros(3))
    np.testing.assert_allclose(orientation_fit(s, T, Tt, 3), c, atol=1e-9)


def test_bad_coefficients_and_options_are_refused() -> None:
    with pytest.raises(ConfigError, match="2 \\* n finite"):
        orientation_angles([0.1, 0.2, 0.3], np.array([0.5]))
    with pytest.raises(ConfigError, match="2 \\* n finite"):
        orientation_angles([0.1, math.nan], np.array([0.5]))
    with pytest.raises(ConfigError, match="shape='ocp'"):
        DesignOptions(orientation="free", shape="spline")
    with pytest.raises(ConfigError, match="no tilt"):
        DesignOptions(orientation="free", shape="ocp", tilt=0.5)
    with pytest.raises(ConfigError, match="COBYLA"):
        DesignOptions(orientation="free", shape="ocp", ocp_solver="slsqp")
    with pytest.raises(ConfigError, match="orientation must be"):
        DesignOptions(orientation="sideways")
    with pytest.raises(ConfigError, match="orientation_pivot"):
        DesignOptions(orientation_pivot="elbow")
    with pytest.raises(ConfigError, match="orientation_knots"):
        DesignOptions(orientation_knots=0)


def test_a_knot_law_with_a_free_orientation_has_bounded_joint_accelerations(
    short_path: DesignPath,
) -> None:
    """The tilt is smooth in s, so the knot law's jumps in s_ddot stay bounded.

    The IK joints reproduce the turned poses (FK), the pivot keeps its nominal path,
    the tray is upright at rest, and the finite-difference joint accelerations of
    the sampled motion (an independent check: ``check_joint_trajectory``) stay
    within the limits once the law is scaled to the evaluation's joint margin.
    """
    tray = lab_tray_2025()
    opts = DesignOptions(
        shape="ocp", orientation="free", model="multimode", check_models=()
    )
    base = rigid_body_bound(short_path, opts, n_knots=12)
    c = (0.15, -0.1, 0.2, 0.05, 0.1, -0.15, 0.05, 0.1)
    law = KnotLaw(base.knots, base.b, c)
    ev = evaluate_candidates(short_path, tray, [law], opts, sloshing=False)[0]
    worst = max(ev.speed_ratio**2, ev.accel_ratio)
    law = law.scaled(0.99 / worst)
    assert law.orientation == c
    mo = _realise(short_path, [law], opts, settle=0.0, tray=tray)
    assert mo.ik_ok == [True] and mo.tilt is not None
    n = mo.lengths[0]
    q = mo.q[0, :n]
    robot = short_path.robot
    T = robot.fk(q) @ short_path.flange2tcp
    np.testing.assert_allclose(T, mo.tcp2world[0, :n], atol=1e-9)
    # the pivot (the pendulum centroid) keeps the untilted motion's path
    plain = _realise(
        short_path, [KnotLaw(law.knots, law.b)], DesignOptions(), settle=0.0
    )
    p = compensation_point(tray)
    T0 = plain.tcp2world[0, :n]
    np.testing.assert_allclose(
        T[:, :3, 3] + T[:, :3, :3] @ p, T0[:, :3, 3] + T0[:, :3, :3] @ p, atol=1e-9
    )
    assert 0.05 < float(mo.tilt[0].max()) < 0.5
    assert float(mo.tilt[0, 0]) < 1e-9 and float(mo.tilt[0, n - 1]) < 1e-9
    t = np.arange(n) * opts.dt
    rep = check_joint_trajectory(robot, t, q, safety_factor=1.0, acceleration="fail")
    assert rep.ok, rep.failures


def test_the_cli_refuses_a_free_orientation_without_the_knot_law(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, s = run_optimize(
        ["x.csv", "--joints", "--shape", "spline", "--orientation", "free"], tmp_path
    )
    assert code == 1 and s == {}
    assert "orientation='free' needs shape='ocp'" in capsys.readouterr().err
    code, _ = run_optimize(
        ["x.csv", "--joints", "--shape", "ocp", "--orientation-knots", "0"], tmp_path
    )
    assert code == 1
    assert "orientation_knots must be >= 1" in capsys.readouterr().err


def test_the_compensated_warm_start_carries_the_spline_optimum_s_tilt(
    short_path: DesignPath,
) -> None:
    """``orientation_warm_tilt``: the compensation optimum's tilt on the splines."""
    tray = lab_tray_2025()
    opts = DesignOptions(
        shape="ocp",
        orientation="free",
        orientation_warm_tilt=1.0,
        tilt_smoothing=0.04,
        model="multimode",
        check_models=(),
        eta_lim=0.03,
        ocp_iterations=40,
        ocp_restarts=0,
        spline_weights=4,
    )
    knots = np.linspace(0.0, 1.0, 9)
    counter = _Counter()
    law = _compensated_warm_start(short_path, tray, opts, knots, counter)
    assert counter.n > 0 and law.knots == tuple(knots) and law.orientation is not None
    assert law.b[0] == law.b[-1] == 0.0 and min(law.b[1:-1]) > 0.0
    # the spline optimum it came from, run again the same way: its tilt
    sp = replace(
        opts,
        shape="spline",
        orientation="path",
        orientation_warm_tilt=None,
        tilt=1.0,
    )
    r = optimize_motion(short_path, tray, sp, baseline=False)
    assert isinstance(r.candidate, SplineLaw) and r.tilt_angle is not None
    s, _, _ = law.profile(opts.dt)
    fitted = np.linalg.norm(orientation_angles(law.orientation, s), axis=-1)
    want = float(np.abs(r.tilt_angle).max())
    assert want > 0.02
    assert float(fitted.max()) == pytest.approx(want, rel=0.35)
    with pytest.raises(ConfigError, match="orientation_warm_tilt"):
        DesignOptions(orientation_warm_tilt=1.5)
