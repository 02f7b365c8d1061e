"""The MuJoCo arm: kinematics equal sloshlab's FK, servos track, no spurious contacts."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.errors import ConfigError, LimitError, ShapeError, SimulationError
from sloshlab.robots import ROBOT_NAMES, Tool, get_robot
from sloshlab.simulation import RobotSimulator, simulate_joint_trajectory
from sloshlab.trajectory.io import read_joint_csv
from tests._tolerances import ATOL_POS

pytestmark = pytest.mark.sim

TOOL = Tool.from_offset((0.0, 0.0, 0.08))
#: Bounds of the actuated mode on the lab's Chapter-4 joint files (docs/notes/issue-8.md):
#: the set-points are written with 6 significant digits, so their second differences
#: (the torque feed-forward) carry ~1 rad/s^2 of rounding noise; what is left is below
#: 1 mrad per joint and 0.5 mm at the TCP -- a tenth of the 5 mm slosh-height
#: resolution the lab's cameras give, so the simulated motion is the commanded one.
MAX_JOINT_ERROR = 1e-3  # rad
MAX_TCP_ERROR = 0.5e-3  # m


def _chapter4_files(matrix_dir):
    files = sorted((matrix_dir / "motions" / "thesis_families" / "joint").glob("*.csv"))
    assert len(files) == 14
    return files


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_mujoco_poses_equal_robot_fk(name, rng):
    robot = get_robot(name)
    with RobotSimulator(robot) as sim:
        lo, hi = (
            robot.joint_limits[:, 0],
            np.minimum(robot.joint_limits[:, 1], 4 * np.pi),
        )
        lo = np.maximum(lo, -4 * np.pi)
        for q in rng.uniform(lo, hi, size=(50, 6)):
            sim.set_joints(q, contacts=False)
            np.testing.assert_allclose(
                sim.pose("flange"), robot.fk(q), rtol=0, atol=ATOL_POS
            )
            np.testing.assert_allclose(
                sim.pose("tcp"), robot.fk(q, tool=TOOL), rtol=0, atol=ATOL_POS
            )


def test_kinematic_playback_container_pose(matrix_dir):
    path = (
        matrix_dir
        / "motions/thesis_families/joint/joints_TILTING_tempo_1.4[s]_angolo_0.5236[rad].csv"
    )
    traj = read_joint_csv(path)
    run = simulate_joint_trajectory("smartsix", traj.t, traj.q, mode="kinematic")
    robot = get_robot("smartsix")
    np.testing.assert_allclose(
        run.container_pose, robot.fk(traj.q, tool=TOOL), rtol=0, atol=ATOL_POS
    )
    assert run.tracking.max_joint_error == 0.0
    assert not run.collided


def test_no_spurious_contacts_at_named_configurations():
    for name in ROBOT_NAMES:
        robot = get_robot(name)
        with RobotSimulator(robot) as sim:
            for key, q in {"zero": np.zeros(6), **robot.start_configurations}.items():
                sim.set_joints(q)
                assert sim.contacts() == [], (name, key)


def test_support_hitting_the_forearm_is_reported():
    # Wrist bent by +126 deg with the forearm horizontal: the camera arm of the support
    # (reaching 21 cm from the container axis, 17.5 cm beyond the wrist centre) swings
    # into the forearm. The contact filter must let this real collision through.
    with RobotSimulator("smartsix") as sim:
        sim.set_joints([0.0, 0.0, -np.pi / 2, 0.0, 2.2, 0.0])
        pairs = {
            frozenset((c.geom1.split("/")[0], c.geom2.split("/")[0]))
            for c in sim.contacts()
        }
    assert frozenset(("link_4", "support")) in pairs


#: Start of the lab's 2025 arc (first row of TO_arc_0.015eta_lim_4containers_180_deg.csv).
LAB_ARC_START = np.array([1.9191434, -0.329823, -2.0862852, 0.0, -1.7564623, 1.8224493])


@pytest.mark.parametrize("sx, sy", [(1, 1), (-1, 1), (-1, -1), (1, -1)])
def test_support_of_an_outer_tray_container_reaches_the_flange(sx, sy):
    # The lab's 2025 tray: cups 81.3 mm off the flange axis in x and y, 106 mm above it.
    # The support's column runs from the tray's underside to the flange; one straight down
    # the container axis stood 115 mm off the flange axis and sat in link 4 at the arc's
    # start (issue 13's verify of c1: the arm was pushed 12 mm off its plan).
    offset = np.array([sx * 0.0813, sy * 0.0813, 0.106])
    with RobotSimulator("smartsix", tool=Tool.from_offset(offset)) as sim:
        sim.set_joints(LAB_ARC_START)
        assert sim.contacts() == []
        sim.set_joints(np.zeros(6))
        assert sim.contacts() == []


def test_arm_self_collision_and_floor_are_reported():
    # Upper arm 150 deg forward, elbow folded to -168 deg: the forearm dives into the floor
    # and the wrist comes back into the turret. Only the pairs overlapping at q = 0 (the
    # turret on the pedestal, the wrist primitives) are excluded, so these are reported.
    with RobotSimulator("smartsix") as sim:
        assert sim.excluded_pairs == [("base_link", "link_1"), ("link_4", "link_6")]
        sim.set_joints([0.0, 2.6, -2.94, 0.0, 0.0, 0.0])
        pairs = {
            frozenset((c.geom1.split("/")[0], c.geom2.split("/")[0]))
            for c in sim.contacts()
        }
    assert frozenset(("link_1", "link_5")) in pairs
    assert frozenset(("floor", "link_3")) in pairs


def test_actuated_tracking_on_chapter4_trajectories(matrix_dir):
    worst = 0.0
    for path in _chapter4_files(matrix_dir):
        traj = read_joint_csv(path)
        run = simulate_joint_trajectory("smartsix", traj.t, traj.q, mode="actuated")
        assert run.tracking.max_joint_error < MAX_JOINT_ERROR, (
            path.name,
            run.tracking.summary(),
        )
        assert run.tracking.max_position_error < MAX_TCP_ERROR, (
            path.name,
            run.tracking.summary(),
        )
        assert not run.collided, (path.name, run.contacts[:1])
        # the achieved pose is the simulator's, and it equals FK of the achieved joints
        np.testing.assert_allclose(
            run.container_pose,
            get_robot("smartsix").fk(run.q, tool=TOOL),
            rtol=0,
            atol=ATOL_POS,
        )
        worst = max(worst, run.tracking.max_joint_error)
    assert (
        worst > 1e-6
    )  # the servos are real: they do not reproduce the command exactly


def test_holding_still_under_gravity_is_stable():
    # 10 s at rest in a stretched pose (forearm horizontal): with gravity compensation
    # and the servos, the arm must not drift (and the 2 ms step must stay stable).
    robot = get_robot("smartsix")
    q = robot.start_configurations["lar_home"]
    with RobotSimulator(robot) as sim:
        sim.reset(q)
        for _ in range(5000):
            sim.step(q)
        assert np.abs(sim.q - q).max() < 1e-9
        assert np.abs(sim.qd).max() < 1e-9


def test_step_response_settles():
    # A 0.1 rad step on every joint: a critically damped servo settles without overshoot
    # beyond a few percent and reaches the set-point within 0.5 s.
    robot = get_robot("smartsix")
    q0 = robot.start_configurations["rotdec"]
    with RobotSimulator(robot) as sim:
        sim.reset(q0)
        target = q0 + 0.1
        peak = np.zeros(6)
        for _ in range(250):
            sim.step(target)
            peak = np.maximum(peak, (sim.q - q0) / 0.1)
        assert np.abs(sim.q - target).max() < 1e-3
        assert peak.max() < 1.1


def test_pd_lag_matches_servo_theory():
    # Without feed-forward a PD servo following a ramp at speed v lags by
    # e = (kv + b) v / kp (b = joint damping 0.5 N m s/rad): the textbook steady state.
    # With velocity feed-forward the servo lag vanishes: what is left is the damping term
    # b v / kp, up to the uncompensated centrifugal coupling of the moving arm (< 1e-5 rad).
    robot = get_robot("smartsix")
    q0 = robot.start_configurations["rotdec"]
    v = np.array([0.2, 0.1, 0.1, 0.3, 0.3, 0.5])
    lags = {}
    for ff in ("none", "velocity"):
        with RobotSimulator(robot, feedforward=ff) as sim:
            kp, kv = sim.gains
            sim.reset(q0)
            dt = sim.timestep
            for k in range(1500):
                sim.step(q0 + v * k * dt, v)
            lags[ff] = (
                q0 + v * 1500 * dt
            ) - sim.q  # set-point k is reached at step k + 1
    np.testing.assert_allclose(lags["none"], (kv + 0.5) * v / kp, rtol=0.05, atol=0)
    np.testing.assert_allclose(lags["velocity"], 0.5 * v / kp, rtol=0, atol=1e-5)


def test_bad_inputs():
    t = np.arange(5) * 0.002
    q = np.tile(get_robot("smartsix").home, (5, 1))
    with pytest.raises(ShapeError, match="Expected joint trajectory"):
        simulate_joint_trajectory("smartsix", t, q[:, :5])
    with pytest.raises(ShapeError, match="to match q"):
        simulate_joint_trajectory("smartsix", t[:4], q)
    with pytest.raises(ShapeError, match="strictly increase; sample 2"):
        simulate_joint_trajectory("smartsix", t[[0, 1, 1, 3, 4]], q)
    bad = q.copy()
    bad[3, 2] = 1.0  # the Smart SiX axis 3 is limited to [-170, 0] deg
    with pytest.raises(LimitError, match="sample 3: joint 3"):
        simulate_joint_trajectory("smartsix", t, bad)
    nan = q.copy()
    nan[1, 0] = np.nan
    with pytest.raises(ShapeError, match="non-finite"):
        simulate_joint_trajectory("smartsix", t, nan)
    with pytest.raises(ConfigError, match="mode"):
        simulate_joint_trajectory("smartsix", t, q, mode="dynamic")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        simulate_joint_trajectory("smartsix", t, q, speed=2)  # type: ignore[call-arg]
    with pytest.raises(ConfigError, match="feedforward"):
        RobotSimulator("smartsix", feedforward="pid")  # type: ignore[arg-type]
    with RobotSimulator("smartsix") as sim:
        with pytest.raises(ConfigError, match="unknown frame"):
            sim.pose("gripper")
        with pytest.raises(ShapeError, match=r"shape \(6,\)"):
            sim.step(np.zeros((2, 6)))
    sim.close()
    with pytest.raises(SimulationError, match="closed"):
        sim.set_joints(np.zeros(6))


def test_divergence_raises_simulation_error(tmp_path, monkeypatch):
    # An absurd servo bandwidth (5 kHz) at 2 ms steps is numerically unstable: MuJoCo's
    # bad-acceleration check must surface as a SimulationError, not as silent NaN.
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to ./MUJOCO_LOG.TXT
    robot = get_robot("smartsix")
    q0 = robot.start_configurations["rotdec"]
    with RobotSimulator(robot, bandwidth=2 * np.pi * 5000, feedforward="none") as sim:
        sim.reset(q0)
        with pytest.raises(SimulationError, match="diverged"):
            for _ in range(2000):
                sim.step(q0 + 0.2)
    assert "unstable" in (tmp_path / "MUJOCO_LOG.TXT").read_text()


def test_racer5_actuated_follows_a_fast_move():
    # A rest-to-rest cosine move of every joint of the Racer-5 at about half its speed
    # limits (the thesis' safety factor of 2): the servos stay within the same bounds.
    robot = get_robot("racer5")
    q0 = robot.start_configurations["wrist_up"]
    t = np.arange(0.0, 1.3 + 1e-9, 0.002)  # 1 s of motion, then 0.3 s at rest
    dq = (
        0.5 * robot.velocity_limits * 2 / np.pi * 0.5
    )  # peak speed = dq * pi / (2 * 1 s)
    q = q0 + 0.5 * (1 - np.cos(np.pi * np.minimum(t, 1.0)))[:, None] * dq
    run = simulate_joint_trajectory(robot, t, q)
    assert run.tracking.max_joint_error < MAX_JOINT_ERROR, run.tracking.summary()
    assert run.tracking.max_position_error < MAX_TCP_ERROR, run.tracking.summary()
    assert run.tracking.final_abs.max() < 1e-6  # settled: no steady-state error
