"""The ``sloshlab calibrate`` and ``sloshlab measure`` commands."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytestmark = [pytest.mark.vision, pytest.mark.slow]


def test_measure_cli_writes_csv_and_plot(
    tmp_path: Path, experiment: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    from sloshlab.cli.main import main

    out, png = tmp_path / "measured.csv", tmp_path / "eta.png"
    rc = main(
        ["measure", str(experiment.directory), "-o", str(out), "--plot", str(png)]
    )
    assert rc == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == [
        "t",
        "eta",
        "eta_u",
        "peak_x",
        "peak_y",
        "peak_z",
        "confidence",
        "flags",
    ]
    t = np.array([float(r["t"]) for r in rows])
    eta = np.array([float(r["eta"]) for r in rows])
    ok = np.isfinite(eta)  # frames failing the outlier tests are written as nan
    assert ok.sum() >= eta.size - 2
    assert np.sqrt(np.mean((eta[ok] - experiment.eta(t[ok])) ** 2)) <= 0.5e-3  # metres
    assert png.stat().st_size > 10_000
    assert "wrote" in capsys.readouterr().out


def test_measure_cli_model_method_with_a_fixed_edge_depth(
    tmp_path: Path, experiment: Any
) -> None:
    from sloshlab.cli.main import main

    out = tmp_path / "model.csv"
    args = ["measure", str(experiment.directory), "-o", str(out), "--no-progress"]
    args += ["--method", "model", "--shape", "plane", "--transfer", "linear"]
    assert main([*args, "--edge-depth-mm", "1.0"]) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    eta = np.array([float(r["eta"]) for r in rows])
    ok = np.isfinite(eta)
    assert np.sqrt(np.mean((eta[ok] - experiment.eta(t[ok])) ** 2)) <= 0.3e-3
    bad = tmp_path / "bad.csv"
    assert main([*args, "--edge-depth-mm", "-1", "-o", str(bad)]) == 1
    assert not bad.exists()


def test_measure_cli_error_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from sloshlab.cli.main import main

    rc = main(["measure", str(tmp_path), "-o", str(tmp_path / "m.csv")])
    assert rc == 1
    err = capsys.readouterr().err
    assert err.startswith("error: setup file") and "does not exist" in err


def test_calibrate_extrinsics_cli(tmp_path: Path, experiment: Any) -> None:
    from sloshlab.cli.main import main
    from sloshlab.vision.cameras import read_marker_pose

    out = tmp_path / "left_pose.yaml"
    d = experiment.directory
    rc = main(
        [
            "calibrate",
            "extrinsics",
            "--video",
            str(d / "left.mp4"),
            "--intrinsics",
            str(d / "left.yaml"),
            "--marker-size",
            "0.039",
            "--frames",
            "10",
            "-o",
            str(out),
        ]
    )
    assert rc == 0
    pose = read_marker_pose(out)
    T = experiment.rig.marker2cam_left
    assert np.linalg.norm(pose.marker2cam[:3, 3] - T[:3, 3]) < 5e-3
    assert pose.n_frames == 10


def test_calibrate_intrinsics_cli_chessboard(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    import cv2

    from sloshlab.cli.main import main
    from sloshlab.vision.cameras import read_intrinsics

    # views of a 10x7 chessboard through a known camera, by exact homography
    K = np.array([[500.0, 0, 320.0], [0, 500.0, 240.0], [0, 0, 1]])
    sq_px = 60
    tex = np.full((9 * sq_px, 12 * sq_px), 255, np.uint8)
    for i in range(7):
        for j in range(10):
            if (i + j) % 2 == 0:
                tex[
                    (i + 1) * sq_px : (i + 2) * sq_px, (j + 1) * sq_px : (j + 2) * sq_px
                ] = 0
    paths = []
    for k in range(14):
        rx, ry = rng.uniform(-0.6, 0.6, 2)
        Rx = cv2.Rodrigues(np.array([rx, 0.0, 0.0]))[0]
        Ry = cv2.Rodrigues(np.array([0.0, ry, 0.0]))[0]
        Rz = cv2.Rodrigues(np.array([0.0, 0.0, rng.uniform(-0.4, 0.4)]))[0]
        R = Rz @ Ry @ Rx
        sq = 0.025
        c = np.array([6 * sq, 4.5 * sq, 0.0])
        t = np.array([0.0, 0.0, 0.45]) - R @ c
        # texture pixel (x, y) -> board metres (x, y) * sq / sq_px
        S = np.diag([sq / sq_px, sq / sq_px, 1.0])
        Hm = K @ np.column_stack([R[:, 0], R[:, 1], t]) @ S
        img = cv2.warpPerspective(tex, Hm, (640, 480), borderValue=128)
        p = tmp_path / f"view{k}.png"
        cv2.imwrite(str(p), img)
        paths.append(str(p))
    out = tmp_path / "cam.yaml"
    rc = main(
        [
            "calibrate",
            "intrinsics",
            "--board",
            "chessboard",
            "--squares",
            "10x7",
            "--square-size",
            "0.025",
            "-o",
            str(out),
            *paths,
        ]
    )
    assert rc == 0
    intr = read_intrinsics(out)
    np.testing.assert_allclose(
        intr.camera_matrix[[0, 1, 0, 1], [0, 1, 2, 2]],
        [500.0, 500.0, 320.0, 240.0],
        rtol=0,
        atol=3.0,
    )
    assert intr.rms is not None and intr.rms < 0.3


def test_commands_registered_without_heavy_imports() -> None:
    import subprocess
    import sys

    code = (
        "import sys; from sloshlab.cli.main import build_parser; build_parser(); "
        "import sloshlab.vision.measure, sloshlab.vision.synthetic; "
        "print(sorted(m for m in ('cv2', 'av', 'yaml') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]"
