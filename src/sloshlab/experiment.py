"""Orchestration: chain the library calls of one (virtual) experiment campaign.

The main job, ``sloshlab demo``, runs :func:`run_demo`. Each stage is a plain library
call, so a real-robot run chains the same calls with a different executor:

1. plan: the thesis' Chapter-4 test motions from the parameterized generators of
   :mod:`sloshlab.trajectory` (each is checked against the vendored lab file of the same
   name, MIT licence);
2. solve: continuous IK on the Smart SiX from each family's start configuration;
3. check: continuity, joint limits, joint speeds with the thesis' safety factor 2;
4. write: one joint CSV per motion and a summary.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sloshlab.data import thesis_family_files, thesis_family_of
from sloshlab.errors import IKError
from sloshlab.robots import Tool, check_joint_trajectory, get_robot
from sloshlab.robots.checks import JointCheckReport
from sloshlab.robots.path import solve_relative_tcp_path
from sloshlab.trajectory.io import read_ee_csv, write_joint_csv

__all__ = ["MotionResult", "run_demo", "LAB_TOOL_OFFSET"]

#: The lab's container TCP: 80 mm along the flange z axis [m].
LAB_TOOL_OFFSET = (0.0, 0.0, 0.08)


@dataclass(slots=True)
class MotionResult:
    """What the campaign did with one motion."""

    name: str
    family: str
    start: str
    n_samples: int
    duration: float
    solve_time: float
    lab_file_deviation: float = float("nan")
    t: NDArray[np.float64] | None = None
    q: NDArray[np.float64] | None = None
    branches: list[int] = field(default_factory=list)
    report: JointCheckReport | None = None
    error: str = ""
    joint_csv: Path | None = None

    @property
    def status(self) -> str:
        """``PASS``, ``FAIL`` (solved, a check failed) or ``ERROR`` (not solvable)."""
        if self.error:
            return "ERROR"
        assert self.report is not None
        return "PASS" if self.report.ok else "FAIL"


def run_demo(
    out_dir: str | Path, *, robot_name: str = "smartsix"
) -> list[MotionResult]:
    """Run the robot-side planning check of the Chapter-4 test motions.

    Parameters
    ----------
    out_dir : str or Path
        Folder for ``joints/<motion>.csv`` and ``summary.csv``.
    robot_name : str, optional
        Robot model (the Chapter-4 start configurations exist for the Smart SiX).

    Returns
    -------
    list of MotionResult
    """
    out = Path(out_dir)
    (out / "joints").mkdir(parents=True, exist_ok=True)
    robot = get_robot(robot_name)
    tool = Tool.from_offset(LAB_TOOL_OFFSET)
    results: list[MotionResult] = []
    from sloshlab.trajectory import thesis_family_motions

    lab_files = {p.stem: p for p in thesis_family_files()}
    for name, motion in thesis_family_motions().items():
        family = thesis_family_of(name)
        start = motion.start_configuration or ""
        q0 = robot.start_configurations[start]
        ee = motion.to_ee_trajectory()
        res = MotionResult(name=name, family=family, start=start, n_samples=len(ee.t),
                           duration=ee.duration, solve_time=0.0)
        if name in lab_files:
            lab = read_ee_csv(lab_files[name])
            if lab.pose.shape == ee.pose.shape:
                res.lab_file_deviation = float(np.abs(lab.pose[:, :3] - ee.pose[:, :3]).max())
        t0 = time.perf_counter()
        try:
            jp = solve_relative_tcp_path(robot, ee.transforms(), q0, tool=tool.flange2tcp, t=ee.t)
        except IKError as err:
            res.error = str(err)
            res.solve_time = time.perf_counter() - t0
            results.append(res)
            continue
        res.solve_time = time.perf_counter() - t0
        res.t, res.q = jp.t, jp.q
        res.branches = sorted(set(jp.branch.tolist()))
        res.report = check_joint_trajectory(robot, jp.t, jp.q)
        res.joint_csv = write_joint_csv(out / "joints" / f"{name}.csv", jp.t, jp.q)
        results.append(res)
    _write_summary(out / "summary.csv", results)
    return results


def _write_summary(path: Path, results: list[MotionResult]) -> None:
    import csv

    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["motion", "family", "start", "samples", "duration_s", "lab_file_deviation_m",
                    "status", "worst_speed_ratio", "min_limit_margin_deg", "detail"])
        for r in results:
            if r.report is not None:
                ratio = float(np.max(r.report.max_speed / r.report.speed_limit))
                margin = float(np.degrees(r.report.min_margin.min()))
                detail = r.report.failures[0] if r.report.failures else ""
            else:
                ratio, margin, detail = float("nan"), float("nan"), r.error
            w.writerow([r.name, r.family, r.start, r.n_samples, f"{r.duration:.3f}",
                        f"{r.lab_file_deviation:.3g}", r.status, f"{ratio:.3f}", f"{margin:.2f}",
                        detail])
