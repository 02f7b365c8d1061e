"""Robot data: facts from the thesis, the Comau documents and independent FK."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot
from tests._tolerances import ATOL_POS

PI = np.pi
DEG = PI / 180


def _thesis_dh_fk(theta, d, a, alpha):
    """Standard DH chain written out from thesis eq. 1.1, independent of sloshlab."""
    T = np.eye(4)
    for th, di, ai, al in zip(theta, d, a, alpha, strict=True):
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        T = T @ np.array(
            [
                [ct, -st * ca, st * sa, ai * ct],
                [st, ct * ca, -ct * sa, ai * st],
                [0, sa, ca, di],
                [0, 0, 0, 1],
            ]
        )
    return T


# Thesis §1.3.2 Smart SiX table [mm -> m] and the lab's joint mapping (ComauIK.cpp fk()).
SMARTSIX_D = [0.450, 0, 0, 0.64707, 0, 0.095]
SMARTSIX_A = [0.150, 0.590, 0.130, 0, 0, 0]
SMARTSIX_ALPHA = [-PI / 2, PI, PI / 2, -PI / 2, PI / 2, 0]


def smartsix_theta(q):
    return [-q[0], q[1] - PI / 2, q[2] + PI / 2, -q[3], -q[4], -q[5]]


@pytest.mark.parametrize("family", ["rotdec", "translrotdec", "lemniscate", "tilting"])
def test_chapter4_start_configurations_hold_the_container_upright(family: str) -> None:
    robot = get_robot("smartsix")
    q0 = robot.start_configurations[family]
    T = robot.fk(q0)
    # Container axis = flange z axis: vertical, pointing up (thesis "wrist-up").
    assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-12)
    assert robot.within_limits(q0)


def test_chapter4_start_configurations_match_thesis_equations() -> None:
    robot = get_robot("smartsix")
    # Thesis eq. 4.2 - 4.5.
    assert_allclose(
        robot.start_configurations["rotdec"], [0.65, -0.5, -2.2, 0, -1.7, -0.65]
    )
    assert_allclose(
        robot.start_configurations["translrotdec"], [0.4, 0, -1.8, 0, -1.8, -0.4]
    )
    assert_allclose(
        robot.start_configurations["lemniscate"], [0, -0.1, -1.9, 0, -1.8, 3.14]
    )
    assert_allclose(
        robot.start_configurations["tilting"], [0.4, 0, -1.6, 0, -1.6, -0.4]
    )


def test_smartsix_start_flange_positions_match_lab_fk() -> None:
    # antisloshing.md §5.1: FK of the start poses computed with the lab's MATLAB model.
    robot = get_robot("smartsix")
    expected = {
        "lemniscate": [0.7508, 0, 1.1116],
        "rotdec": [0.4184, -0.3181, 1.1083],
        "translrotdec": [0.7458, -0.3153, 1.1146],
        "tilting": [0.7374, -0.3118, 1.2460],
    }
    for key, p in expected.items():
        assert_allclose(robot.fk(robot.start_configurations[key])[:3, 3], p, atol=1e-4)


def test_smartsix_fk_equals_thesis_dh_with_lab_mapping(
    rng: np.random.Generator,
) -> None:
    robot = get_robot("smartsix")
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], size=(200, 6))
    T = robot.fk(q)
    for k in range(q.shape[0]):
        ref = _thesis_dh_fk(
            smartsix_theta(q[k]), SMARTSIX_D, SMARTSIX_A, SMARTSIX_ALPHA
        )
        assert_allclose(T[k], ref, atol=ATOL_POS)


def test_smartsix_fk_equals_roboticstoolbox_dhrobot(rng: np.random.Generator) -> None:
    rtb = pytest.importorskip("roboticstoolbox")  # dev dependency, installed in CI
    links = [
        rtb.RevoluteDH(d=d, a=a, alpha=al)
        for d, a, al in zip(SMARTSIX_D, SMARTSIX_A, SMARTSIX_ALPHA, strict=True)
    ]
    arm = rtb.DHRobot(links, name="SmartSiX-thesis")
    robot = get_robot("smartsix")
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], size=(100, 6))
    ours = robot.fk(q)
    for k in range(q.shape[0]):
        assert_allclose(
            ours[k], np.asarray(arm.fkine(smartsix_theta(q[k])).A), atol=ATOL_POS
        )


def test_fk_matches_py_opw_kinematics(rng: np.random.Generator) -> None:
    # py-opw-kinematics (Rust rs-opw-kinematics core) with the Comau flip pattern
    # (T, F, T, T, F, T) of robotics.md §2.2; its tool frame is our flange rotated by pi
    # about z.
    popw = pytest.importorskip("py_opw_kinematics")
    for name, prm in [
        (
            "smartsix",
            dict(a1=0.150, a2=-0.130, b=0.0, c1=0.450, c2=0.590, c3=0.64707, c4=0.095),
        ),
        (
            "racer5",
            dict(a1=0.050, a2=-0.050, b=0.0, c1=0.365, c2=0.370, c3=0.38594, c4=0.080),
        ),
    ]:
        model = popw.KinematicModel(
            **prm, offsets=(0.0,) * 6, flip_axes=(True, False, True, True, False, True)
        )
        other = popw.Robot(model, degrees=False)
        robot = get_robot(name)
        q = rng.uniform(
            robot.joint_limits[:, 0], robot.joint_limits[:, 1], size=(300, 6)
        )
        theirs = other.batch_forward(q).as_matrix()
        rz_pi = np.diag([-1.0, -1.0, 1.0, 1.0])
        assert_allclose(robot.fk(q), theirs @ rz_pi, atol=ATOL_POS)


def test_smartsix_zero_pose_points_up() -> None:
    # robotics.md §1.2: at controller zero the arm points straight up, flange at
    # x = a1 - a3 = 0.020 m, z = d1 + a2 + d4 + d6 = 1.78207 m.
    T = get_robot("smartsix").fk(np.zeros(6))
    assert_allclose(T[:3, 3], [0.020, 0.0, 1.78207], atol=ATOL_POS)


def test_racer5_convention_zero_is_upright_and_thesis_initial_is_l_pose() -> None:
    robot = get_robot("racer5")
    # Comau official description: q = 0 is the arm straight up; flange height
    # d1 + a2 + d4 + d6 = 0.365 + 0.370 + 0.38594 + 0.080 m, x = a1 - a3 = 0.
    assert_allclose(robot.fk(np.zeros(6))[:3, 3], [0.0, 0.0, 1.20094], atol=ATOL_POS)
    # Thesis table 1.1 evaluated at its "initial configuration" theta = [0, -pi/2, 0, 0, 0, 0]
    # (the L-pose, robotics.md: 0.516, 0, 0.785) is q = [0, 0, -pi/2, 0, 0, 0] here.
    ref = _thesis_dh_fk(
        [0, -PI / 2, 0, 0, 0, 0],
        [0.365, 0, 0, 0.38594, 0, 0.080],
        [0.050, 0.370, 0.050, 0, 0, 0],
        [-PI / 2, 0, -PI / 2, PI / 2, -PI / 2, 0],
    )
    T = robot.fk(robot.start_configurations["thesis_initial"])
    assert_allclose(T[:3, 3], ref[:3, 3], atol=ATOL_POS)
    assert_allclose(T[:3, 3], [0.51594, 0.0, 0.785], atol=ATOL_POS)


def test_limits_are_the_datasheet_values() -> None:
    ss = get_robot("smartsix")
    assert_allclose(
        np.degrees(ss.joint_limits),
        [[-170, 170], [-85, 155], [-170, 0], [-210, 210], [-130, 130], [-2700, 2700]],
    )
    # Comau spec sheet: 140/160/170/450/375/550 deg/s == SmartSix.m qp_max.
    assert_allclose(
        ss.velocity_limits,
        [2.44346, 2.79253, 2.96706, 7.85398, 6.54498, 9.59931],
        atol=1e-5,
    )
    r5 = get_robot("racer5")
    assert_allclose(np.degrees(r5.velocity_limits), [360, 300, 330, 500, 500, 800])
    assert r5.multi_turn.tolist() == [False, False, False, True, False, True]


def test_unknown_robot_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="unknown robot 'kuka'"):
        get_robot("kuka")


def test_model_rejects_inconsistent_dh_and_opw() -> None:
    import dataclasses

    from sloshlab.robots.model import RobotModel

    good = get_robot("smartsix")
    fields = {
        f.name: getattr(good, f.name) for f in dataclasses.fields(RobotModel) if f.init
    }
    bad = dict(fields, dh_d=np.array([0.45, 0, 0, 0.65, 0, 0.095]))
    with pytest.raises(ConfigError, match="disagree on the flange position"):
        RobotModel(**bad)
    with pytest.raises(ConfigError, match="lower < upper"):
        RobotModel(**dict(fields, joint_limits=np.zeros((6, 2))))
    with pytest.raises(ConfigError, match="velocity_limits must be > 0"):
        RobotModel(**dict(fields, velocity_limits=-np.ones(6)))
