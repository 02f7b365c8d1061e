"""The lab's arc by multiple shooting (IPOPT), end to end, checked from the written joints.

``--shape ocp --ocp-solver ipopt --orientation free --orientation-pivot tcp
--margin-mm 1``: the issue-13 target on the lab's problem (4 containers, eta_lim
15 mm, the Smart SiX's speed and acceleration limits): at least 15 % shorter than
the lab's 1.842 s (<= 1.566 s), every container <= 15 mm under multimode, within
10 % of the rigid-body bound (1.474 s). The peaks are re-predicted from
``joints.csv`` alone (FK -> tray poses -> container motions -> multimode), and the
joints' finite-difference accelerations are checked against the limits. This is
the suite's longest test (two IPOPT solves, 87 and 57 iterations of 1.5-3 s each
on a 2-core machine: ~7 min).
"""

from __future__ import annotations

from pathlib import Path

from tests.optimize.conftest import check_turned_arc, run_lab_arc

LAB_DURATION = 1.842
RIGID_BODY_BOUND = 1.474


def test_lab_arc_by_multiple_shooting_meets_the_target_from_the_written_joints(
    tmp_path: Path, matrix_dir: Path
) -> None:
    out = tmp_path / "arc"
    s = run_lab_arc(
        matrix_dir,
        out,
        *("--shape", "ocp", "--ocp-solver", "ipopt", "--orientation", "free"),
        *("--orientation-pivot", "tcp", "--margin-mm", "1"),
    )
    assert s["model"] == "multimode" and s["check_models"] == []
    dur = s["duration_s"]
    # the targets
    assert dur <= 0.85 * LAB_DURATION
    rb = s["rigid_body_bound_s"]
    assert abs(rb - RIGID_BODY_BOUND) < 0.01 and rb <= dur <= 1.10 * rb
    # the pin: measured 1.498 s (2 rounds: 87 + 57 iterations; multimode 13.92-13.99
    # mm, q1 at 0.970 v_max and 0.990 a_max), + 1 %
    assert dur <= 1.513
    rounds = s["law"]["ipopt"]["rounds"]
    assert 1 <= len(rounds) <= 3 and rounds[-1]["check_margin"] >= 0.0
    assert s["orientation"]["solver"] == "ipopt"
    # independent: from the written joints only (FD joint check included); the tray
    # turns, and is upright (as the path) at both ends
    check_turned_arc(out, s, 0.015 - 0.001)
    report = (out / "report.md").read_text()
    assert "* IPOPT (multiple shooting, 60 intervals" in report
