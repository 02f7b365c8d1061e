"""The lab's 2025 arc problem, shared by the issue-13 benchmarks.

The path is the forward kinematics of the lab's joint file
``motions/multicontainer_2025/TO_arc_0.015eta_lim_4containers_180_deg.csv`` (its moving
part), on the Smart SiX, with the lab's 4-container tray
(:func:`~sloshlab.sloshing.tray.lab_tray_2025`). Needs the lab data: ``SLOSHLAB_SHARED``
or ``../shared`` next to the repository.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from sloshlab.design import DesignPath
from sloshlab.design.report import moving_part
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.robots import get_robot
from sloshlab.robots.model import RobotModel
from sloshlab.sloshing.tray import Tray, lab_tray_2025
from sloshlab.trajectory.io import read_joint_csv

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SLOSHLAB_SHARED", REPO.parent / "shared"))
ARC = (
    SHARED
    / "data/matrix/motions/multicontainer_2025/TO_arc_0.015eta_lim_4containers_180_deg.csv"
)


@dataclass(frozen=True)
class ArcProblem:
    """The robot, the tray, the lab's joint file and the design path built from it."""

    robot: RobotModel
    tray: Tray
    joints: JointTrajectory
    path: DesignPath


def lab_arc() -> ArcProblem:
    """Load the lab's arc problem (as ``sloshlab optimize --joints`` builds it)."""
    robot = get_robot("smartsix")
    tray = lab_tray_2025()
    jt = read_joint_csv(ARC)
    path = DesignPath.from_joints(robot, moving_part(jt.q), tray.flange2tcp)
    return ArcProblem(robot, tray, jt, path)
