"""The lab's arc with tilt compensation, end to end, checked from the written joints.

The issue's target (<= 1.564 s, 15 % under the lab's 1.842 s) is not reached
(docs/notes/issue-13.md, Session 3 design): this pins what is reached, so that a
regression fails. The peaks are re-predicted from ``joints.csv`` alone (FK -> tray
poses -> container motions -> models), not taken from the optimiser.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sloshlab.sloshing.tray import lab_tray_2025, predict_trays, tray_motions_batch
from tests.optimize.conftest import run_lab_arc, written_tray_poses


def test_lab_arc_with_tilt_is_pinned_and_holds_from_the_written_joints(
    tmp_path: Path, matrix_dir: Path
) -> None:
    """Spline law, half compensation, multimode optimised, P6D in the constraint.

    Measured 2.010 s (no tilt, the same models and law: 2.17 s; the knot law
    without tilt under NL2 + multimode: 2.020 s); the lab's motion is 1.842 s and
    exceeds 15 mm under multimode and breaks q1's a_max by 1.13x.
    """
    out = tmp_path / "arc"
    s = run_lab_arc(
        matrix_dir,
        out,
        *("--shape", "spline", "--tilt", "0.5", "--tilt-smoothing-s", "0.04"),
        *("--check-model", "P6D"),
    )
    assert s["model"] == "multimode" and s["check_models"] == ["P6D"]
    dur = s["duration_s"]
    # the pin: measured 2.010 s (session 3c; 2.016 s before the smoothed-knot-law
    # warm starts) + 1 %; the target 1.564 s is missed
    assert dur <= 2.03
    assert dur >= s["rigid_body_bound_s"]  # 1.474 s without tilt
    tl = s["tilt"]
    assert tl["factor"] == 0.5 and 3.0 < tl["max_tilt_deg"] < 25.0
    assert tl["rigid_body_bound_with_tilt_s"] <= dur + 1e-9
    # independent: from the written joints only
    tray = lab_tray_2025()
    t, T, n = written_tray_poses(out, dur)
    ms = tray_motions_batch(t, T[None], tray)
    for model in ("multimode", "P6D"):
        peaks = predict_trays(ms, tray, model)[0].peaks
        assert peaks.max() <= 0.015 - 0.0005 + 1e-5, (model, peaks)
        reported = [c["peaks_mm_by_model"][model] for c in s["containers"]]
        np.testing.assert_allclose(peaks * 1e3, reported, rtol=0.01)
    # the tray really tilts: the written poses are not the untilted path's
    tilt = np.degrees(np.arccos(np.clip(T[:n, 2, 2], -1, 1)))
    start_tilt = tilt[0]
    assert float(np.abs(tilt - start_tilt).max()) > 3.0
