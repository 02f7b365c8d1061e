"""Multiple shooting with CasADi/IPOPT (``shape="ocp", ocp_solver="ipopt"``).

Every figure here is checked against something the problem does not contain:
the law against its closed form, the problem's own liquid (CasADi, RK4 on the
intervals) against sloshlab's multimode model (numba, 2 ms) on the same turned
motion, and every optimum against the written joints (sloshlab's IK, FK, the
joint-limit checker with finite-difference accelerations, the models).
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np
import pytest

from sloshlab.design import (
    DesignOptions,
    DesignPath,
    optimize_motion,
)
from sloshlab.design.optimize import _realise
from sloshlab.design.shooting import ShootingLaw, _problem, _rollout, _tables
from sloshlab.errors import ConfigError, MissingDependencyError
from sloshlab.robots import get_robot
from sloshlab.robots.checks import check_joint_trajectory
from sloshlab.sloshing.tray import (
    Tray,
    lab_tray_2025,
    predict_trays,
    tray_motions_batch,
)
from tests.optimize.conftest import Q_START

DT = 0.002


#: The small problem's options: multimode inside and as the check, 5 mm.
SMALL = DesignOptions(
    model="multimode",
    check_models=(),
    eta_lim=0.005,
    margin=0.0005,
    shape="ocp",
    ocp_solver="ipopt",
    ocp_intervals=20,
    ipopt_iterations=200,
    settle=1.0,
)


def test_law_samples_its_closed_form_and_ends_at_rest() -> None:
    # bang-bang: s'' = +4/T^2 then -4/T^2, so s = 2 (t/T)^2 up to T/2
    T, n = 1.0, 10
    a = 4.0 / T**2
    law = ShootingLaw(T, tuple((a,) if k < n // 2 else (-a,) for k in range(n)))
    s, sd, sdd = law.profile(DT)
    t = np.arange(s.shape[0]) * DT
    assert s.shape == (501,) and law.duration(DT) == pytest.approx(T)
    np.testing.assert_allclose(
        s, np.where(t <= 0.5, 2 * t**2, 1 - 2 * (1 - t) ** 2), atol=1e-12
    )
    np.testing.assert_allclose(sd[:250], 4 * t[:250], atol=1e-12)
    assert sdd[0] == a and sdd[300] == -a and sdd[-1] == 0.0 and sd[-1] == 0.0
    assert law.angles(DT) is None
    # a duration off the grid: slowed by less than one sample, still rest to rest
    slow = ShootingLaw(1.0011, law.controls).scaled(1.0)
    s2, sd2, _ = slow.profile(DT)
    assert slow.duration(DT) == pytest.approx(1.002)
    assert s2[-1] == 1.0 and sd2[-1] == 0.0 and np.all(np.diff(s2) >= 0)
    # scaling: lam times the accelerations, duration / sqrt(lam)
    fast = law.scaled(4.0)
    assert fast.total == pytest.approx(0.5)
    np.testing.assert_allclose(fast.profile(DT)[0], s[::2], atol=1e-12)


def test_the_problems_liquid_is_sloshlabs_multimode_on_a_turned_motion() -> None:
    """The lab tray, a 1.2 s law with a tilt: CasADi's RK4 at T/60 vs sloshlab at 2 ms.

    Independent of the optimiser: the same controls are realised by sloshlab
    (its own IK of the turned poses, FK, container motions, numba multimode). The
    law brakes hard up to its last instant (a bang-bang ``s''``) and the tilt's
    direction turns, so the two things the problem's kinematics must get right show:
    the path's derivatives at ``s = 1`` (a B-spline's vanish past its grid) and the
    twist of its frame (the minimal rotation from ``z`` spins about the axis; the
    liquid's equations hold in a twist-free frame).
    """
    robot = get_robot("smartsix")
    tray = lab_tray_2025()
    u = np.linspace(0.0, 1.0, 200)[:, None]
    q = Q_START + u * np.array([-0.9, 0.0, 0.0, 0.0, 0.0, -0.3])
    path = DesignPath.from_joints(robot, q, tray.flange2tcp)
    opts = replace(SMALL, orientation="free", orientation_pivot="tcp", eta_lim=0.02)
    n, T = 60, 1.2
    ctl = np.zeros((3, n))
    ctl[0] = np.where(np.arange(n) < n // 2, 4.0, -4.0) / T**2  # s(T) = 1, at rest
    # a tilt that returns upright at rest, its direction turning: alpha +c, -c, -c,
    # +c in quarters, beta the same in sixths over the first two thirds
    pattern = np.array([1.0, -1.0, -1.0, 1.0])
    ctl[1] = 0.8 * np.repeat(pattern, n // 4)
    ctl[2, : 4 * (n // 6)] = -1.2 * np.repeat(pattern, n // 6)
    law = ShootingLaw(T, tuple(tuple(c) for c in ctl.T))
    tab = _tables(path, opts, np.zeros(3))
    pb = _problem(tab, tray, np.zeros(3))
    roll = _rollout(pb, T, ctl, 25)
    inner = np.sqrt(np.asarray(pb.eta2.map(roll["X"].shape[1])(roll["X"])))  # (4, n+26)
    mo = _realise(path, [law], opts, settle=0.5, tray=tray)
    assert mo.tilt is not None and np.degrees(mo.tilt.max()) > 3.0
    ms = tray_motions_batch(mo.t, mo.tcp2world, tray)
    eta = predict_trays(ms, tray, "multimode")[0].eta  # (m, 4)
    t_nodes = np.concatenate([np.arange(n + 1) * T / n, T + 0.02 * np.arange(1, 26)])
    ref = np.stack([np.interp(t_nodes, mo.t, eta[:, j]) for j in range(4)])
    peak = float(eta.max())
    assert peak > 0.004  # the liquid really moves
    # measured: node values within 0.10 % of the peak (1.3 % before the two fixes)
    err = np.abs(inner - ref).max() / peak
    assert err <= 0.003, err
    # the constrained points (after every substep, the tail's nodes) miss the peaks
    # between them by 0.01-0.19 % here
    np.testing.assert_allclose(roll["eta"].max(axis=1), eta.max(axis=0), rtol=0.005)


def test_small_problem_optimum_holds_independently_and_beats_cobyla(
    one_cup: tuple[DesignPath, Tray],
) -> None:
    path, tray = one_cup
    res = optimize_motion(path, tray, SMALL)
    assert isinstance(res.candidate, ShootingLaw)
    assert res.solver is not None and res.solver.rounds
    # independent: FK of the written joints -> sloshlab's multimode, and the checker
    rep = check_joint_trajectory(
        path.robot, res.t, res.q, safety_factor=1.0, acceleration="fail"
    )
    assert rep.ok, rep.failures
    qq = np.vstack([res.q, np.repeat(res.q[-1:], 500, axis=0)])
    tt = np.arange(qq.shape[0]) * DT
    ms = tray_motions_batch(tt, (path.robot.fk(qq) @ path.flange2tcp)[None], tray)
    peak = float(predict_trays(ms, tray, "multimode")[0].peaks.max())
    assert peak <= SMALL.eta_lim - SMALL.margin + 1e-9
    assert res.rigid_body_bound is not None and res.baseline is not None
    assert res.rigid_body_bound - 2 * DT <= res.duration < res.baseline[1].duration
    # far from the joint limits: the liquid (with the check's tightening) limits it
    assert res.evaluation.speed_ratio < 0.9 and res.evaluation.accel_ratio < 0.9
    assert 0.0 <= res.evaluation.margin < 0.2
    # measured 1.154 s (2 rounds, 85 + 53 iterations: the first misses the check by
    # 0.17 mm, the peaks between its constrained points; the second's internal limit
    # is lowered by that bias and leaves 0.03 mm); COBYLA on the knot law 1.544 s,
    # the thesis law 1.630 s
    assert res.duration <= 1.17
    cob = optimize_motion(
        path, tray, replace(SMALL, ocp_solver="cobyla"), baseline=False
    )
    assert res.duration <= 0.85 * cob.duration, (res.duration, cob.duration)


def test_options_and_the_missing_extra_give_clear_errors(
    one_cup: tuple[DesignPath, Tray], monkeypatch: pytest.MonkeyPatch
) -> None:
    with pytest.raises(ConfigError, match="ocp_solver='ipopt' needs shape='ocp'"):
        DesignOptions(ocp_solver="ipopt")
    with pytest.raises(ConfigError, match="ocp_solver='ipopt' needs shape='ocp'"):
        DesignOptions(shape="ocp", ocp_solver="ipopt", tilt=0.5)
    with pytest.raises(ConfigError, match="ocp_solver must be one of"):
        DesignOptions(shape="ocp", ocp_solver="newton")
    with pytest.raises(ConfigError, match="ocp_intervals must be an integer >= 4"):
        replace(SMALL, ocp_intervals=2)
    with pytest.raises(ConfigError, match="ocp_tilt_max must be in"):
        replace(SMALL, ocp_tilt_max=1.0)
    with pytest.raises(ConfigError, match="control of interval 1 is not finite"):
        ShootingLaw(1.0, ((1.0,), (float("nan"),)))
    with pytest.raises(ConfigError, match="positive finite duration"):
        ShootingLaw(float("nan"), ((1.0,),))
    path, tray = one_cup
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(MissingDependencyError, match=r"sloshlab\[design\]"):
        optimize_motion(path, tray, SMALL, baseline=False)
