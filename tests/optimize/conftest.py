"""Shared helpers of the ``tests/optimize`` tests."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from sloshlab.cli.main import main
from sloshlab.design import DesignPath
from sloshlab.robots import get_robot
from sloshlab.robots.checks import check_joint_trajectory
from sloshlab.sloshing import Container
from sloshlab.sloshing.tray import (
    Tray,
    TrayContainer,
    lab_tray_2025,
    predict_trays,
    tray_motions_batch,
)
from sloshlab.trajectory.io import read_joint_csv

#: A Smart SiX configuration the small test paths start from [rad].
Q_START = np.array([1.9191434, -0.329823, -2.0862852, 0.0, -1.7564623, 1.8224493])

#: The lab's 2025 time-optimal arc (joint file), relative to the matrix data.
LAB_ARC = "motions/multicontainer_2025/TO_arc_0.015eta_lim_4containers_180_deg.csv"

#: The lab's 4-container tray file.
LAB_TRAY = Path(__file__).resolve().parents[2] / "examples/trays/lab_2025.yaml"


#: Joint sweep of the one-cup problem (q1, q6) from :data:`Q_START` [rad].
ONE_CUP_DQ = np.array([-0.7, 0.0, 0.0, 0.0, 0.0, -0.2])


@pytest.fixture(scope="module")
def one_cup() -> tuple[DesignPath, Tray]:
    """A q1/q6 sweep with one cup off the tray's centre (R 35 mm, h 49 mm)."""
    robot = get_robot("smartsix")
    tray = Tray(
        (TrayContainer("c1", (0.08, 0.08, 0.0), Container(0.035, 0.049)),),
        tool_offset=(0.0, 0.0, 0.106),
    )
    u = np.linspace(0.0, 1.0, 200)[:, None]
    path = DesignPath.from_joints(robot, Q_START + u * ONE_CUP_DQ, tray.flange2tcp)
    return path, tray


@pytest.fixture(scope="module")
def short_path() -> DesignPath:
    """A short q1/q6 sweep from :data:`Q_START` with the lab tray's tool."""
    robot = get_robot("smartsix")
    u = np.linspace(0.0, 1.0, 150)[:, None]
    q = Q_START + u * np.array([-0.6, 0.0, 0.0, 0.0, 0.0, -0.4])
    return DesignPath.from_joints(robot, q, lab_tray_2025().flange2tcp)


def run_lab_arc(matrix_dir: Path, out: Path, *flags: str) -> dict[str, Any]:
    """Run ``sloshlab optimize`` on the lab's arc problem plus ``flags``; its summary.

    The lab's joint file (``--joints``), the lab tray, eta_lim 15 mm; asserts exit 0.
    """
    args = [str(matrix_dir / LAB_ARC), "--joints", "--tray", str(LAB_TRAY)]
    code, summary = run_optimize([*args, "--eta-lim-mm", "15", *flags], out)
    assert code == 0
    return summary


def written_tray_poses(
    out: Path, duration: float, rest: float = 1.5, dt: float = 0.002
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Tray poses from ``OUT/joints.csv`` alone (FK), after its joint-limit check.

    Asserts that the file lasts ``duration`` and passes ``check_joint_trajectory``
    (positions, speeds and finite-difference accelerations; the lab's Smart SiX).

    Returns
    -------
    t : ndarray, shape (n + r,)
        Time [s], with ``rest`` seconds at the last sample appended.
    poses : ndarray, shape (n + r, 4, 4)
        Tray (TCP) poses of the lab tray's tool.
    n : int
        Samples of the motion itself.
    """
    robot = get_robot("smartsix")
    jt = read_joint_csv(out / "joints.csv")
    assert jt.t[-1] == pytest.approx(duration)
    rep = check_joint_trajectory(
        robot, jt.t, jt.q, safety_factor=1.0, acceleration="fail"
    )
    assert rep.ok, rep.failures  # position, speed and acceleration limits kept
    q = np.vstack([jt.q, np.repeat(jt.q[-1:], int(round(rest / dt)), axis=0)])
    t = np.arange(q.shape[0]) * dt
    return t, robot.fk(q) @ lab_tray_2025().flange2tcp, jt.q.shape[0]


def check_turned_arc(out: Path, summary: dict[str, Any], peak_max: float) -> None:
    """Check a turned lab-arc optimum from ``OUT/joints.csv`` alone.

    The joints pass :func:`written_tray_poses`' limit check; FK -> tray poses ->
    container motions -> multimode gives every peak ``<= peak_max`` [m] and the
    summary's multimode peaks within 1 %; the tray turns by more than 3 deg and is
    upright, as the path, at both ends (within 0.5 deg).
    """
    tray = lab_tray_2025()
    t, T, n = written_tray_poses(out, summary["duration_s"])
    ms = tray_motions_batch(t, T[None], tray)
    peaks = predict_trays(ms, tray, "multimode")[0].peaks
    assert peaks.max() <= peak_max + 1e-5, peaks
    reported = [c["peaks_mm_by_model"]["multimode"] for c in summary["containers"]]
    np.testing.assert_allclose(peaks * 1e3, reported, rtol=0.01)
    tilt = np.degrees(np.arccos(np.clip(T[:n, 2, 2], -1, 1)))
    assert float(np.abs(tilt - tilt[0]).max()) > 3.0
    assert abs(float(tilt[-1] - tilt[0])) < 0.5


def run_optimize(args: Sequence[str], out: Path) -> tuple[int, dict[str, Any]]:
    """Run ``sloshlab optimize ARGS -o OUT``; return the exit status and the summary.

    The summary is ``{}`` when the run wrote none (an error exit).
    """
    code = main(["optimize", *args, "-o", str(out)])
    f = out / "summary.json"
    summary: dict[str, Any] = json.loads(f.read_text()) if f.is_file() else {}
    return code, summary
