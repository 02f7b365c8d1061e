"""The lab's arc with a free tray orientation, end to end, checked from the written joints.

``--shape ocp --orientation free --orientation-pivot tcp``: the knot law and two
tilt-angle B-splines of the progress, optimised together under the joint limits and
multimode (the issue target's model). The target (<= 1.564 s) is not reached
(docs/notes/issue-13.md, Session 4): this pins what is reached. The peaks are
re-predicted from ``joints.csv`` alone (FK -> tray poses -> container motions ->
models), and the joints' finite-difference accelerations are checked against the
limits: the knot law's jumps in ``s_ddot`` do not break them with a tilt that is
smooth in ``s``.
"""

from __future__ import annotations

from pathlib import Path

from tests.optimize.conftest import check_turned_arc, run_lab_arc


def test_lab_arc_with_a_free_orientation_is_pinned_and_holds_from_the_written_joints(
    tmp_path: Path, matrix_dir: Path
) -> None:
    """Measured 1.788 s (spline law with compensation tilt, multimode only: 1.956 s).

    The lab's motion is 1.842 s, exceeds 15 mm under multimode and breaks q1's a_max
    by 1.13x; the rigid-body bound is 1.474 s, with or without the free orientation.
    """
    out = tmp_path / "arc"
    s = run_lab_arc(
        matrix_dir,
        out,
        *("--shape", "ocp", "--orientation", "free", "--orientation-pivot", "tcp"),
    )
    assert s["model"] == "multimode" and s["check_models"] == []
    dur = s["duration_s"]
    # the pin: measured 1.788 s + 1 %; the target 1.564 s is missed
    assert dur <= 1.806
    rb = s["rigid_body_bound_s"]
    assert 1.40 < rb < 1.52 and dur >= rb
    ori = s["orientation"]
    assert ori["mode"] == "free" and ori["pivot"] == "tcp"
    assert ori["knots_per_axis"] == 4
    assert len(ori["coefficients_deg"]["about_x"]) == 4
    assert len(ori["coefficients_deg"]["about_y"]) == 4
    assert 3.0 < ori["max_tilt_deg"] < 29.0
    assert ori["rigid_body_bound_free_orientation_s"] <= rb + 1e-9
    assert s["unshaped_duration_s"] > dur
    report = (out / "report.md").read_text()
    assert "* free orientation: 4 coefficients per axis, pivot tcp" in report
    assert "rigid-body bound with the orientation free" in report
    # independent: from the written joints only (FD joint check included); the tray
    # really turns, and is upright (as the path) at both ends
    check_turned_arc(out, s, 0.015 - 0.0005)
