"""Robot models (as data) and kinematics of the Comau Smart SiX and Racer-5.

>>> from sloshlab.robots import get_robot, Tool
>>> robot = get_robot("smartsix")
>>> q_branches, valid = robot.ik(robot.fk(robot.start_configurations["rotdec"]))
>>> int(valid.sum())
8
"""

from sloshlab.robots.checks import JointCheckReport, check_joint_trajectory
from sloshlab.robots.comau import ROBOT_NAMES, get_robot
from sloshlab.robots.kinematics import N_BRANCHES, fk, fk_dh, ik, wrap_angle
from sloshlab.robots.model import OpwParameters, RobotModel
from sloshlab.robots.path import (
    JointPath,
    select_branch,
    solve_path,
    solve_relative_tcp_path,
)
from sloshlab.robots.tool import Tool

__all__ = [
    "N_BRANCHES",
    "ROBOT_NAMES",
    "JointCheckReport",
    "JointPath",
    "OpwParameters",
    "RobotModel",
    "Tool",
    "check_joint_trajectory",
    "fk",
    "fk_dh",
    "get_robot",
    "ik",
    "select_branch",
    "solve_path",
    "solve_relative_tcp_path",
    "wrap_angle",
]
