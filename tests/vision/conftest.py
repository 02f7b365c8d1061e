"""Fixtures of the vision tests: the lab's GoPro calibration and synthetic experiments.

The synthetic experiments are rendered once per session (640x360, a few seconds) in a
temporary folder; ground truth comes from the renderer's known surface motion, camera
poses and audio offset, never from the measurement code.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

CALIB = "calibration/gopro_intrinsics_and_aruco_poses.json"


@pytest.fixture(scope="session")
def lab_calibration(matrix_dir: Path) -> dict[str, Any]:
    """The lab's GoPro intrinsics and ArUco poses (JSON extract of the MATLAB files)."""
    data: dict[str, Any] = json.loads((matrix_dir / CALIB).read_text())
    return data


@pytest.fixture(scope="session")
def lab_intrinsics(lab_calibration: dict[str, Any]) -> Any:
    """The lab GoPro intrinsics in OpenCV's convention (0-based: cx, cy minus 1)."""
    from sloshlab.vision.cameras import CameraIntrinsics

    c = lab_calibration
    K = np.array(c["K_matlab_convention_[[fx,s,cx],[0,fy,cy],[0,0,1]]"], dtype=float)
    K[0, 2] -= 1.0
    K[1, 2] -= 1.0
    k1, k2 = c["RadialDistortion"]
    p1, p2 = c["TangentialDistortion"]
    rows, cols = (int(v) for v in c["ImageSize_rows_cols"])
    return CameraIntrinsics(K, np.array([k1, k2, p1, p2, 0.0]), cols, rows)


@pytest.fixture(scope="session")
def lab_poses(lab_calibration: dict[str, Any]) -> dict[str, np.ndarray]:
    """marker2cam [m] of the left and right GoPro from poses_aruco_2.mat."""
    key = next(k for k in lab_calibration if k.startswith("aruco_poses"))
    poses = lab_calibration[key]
    entry = next(v for k, v in poses.items() if k.endswith("Poses/poses_aruco_2.mat"))
    out = {}
    for side, name in (("left", "poses_L"), ("right", "poses_R")):
        T = np.eye(4)
        T[:3, :3] = np.array(entry[name]["R"])
        T[:3, 3] = np.array(entry[name]["t_mm"]) * 1e-3
        out[side] = T
    return out


@pytest.fixture(scope="session")
def rig(lab_intrinsics: Any) -> Any:
    """Synthetic rig with the lab's GoPro intrinsics scaled to 640x360."""
    from sloshlab.vision.synthetic import default_rig

    return default_rig(640, 360, intrinsics_1080p=lab_intrinsics)


@pytest.fixture(scope="session")
def experiment(tmp_path_factory: pytest.TempPathFactory, rig: Any) -> Any:
    """A 4-s synthetic experiment at 59.94 fps with a known 0.2373 s audio offset."""
    from sloshlab.vision.synthetic import write_synthetic_experiment

    return write_synthetic_experiment(
        tmp_path_factory.mktemp("exp"), rig=rig, duration=4.0, offset=0.2373, seed=1
    )


@pytest.fixture(scope="session")
def ramp_experiment(tmp_path_factory: pytest.TempPathFactory, rig: Any) -> Any:
    """Like ``experiment`` but the light dims and turns blue-ish as the robot moves."""
    from sloshlab.vision.synthetic import write_synthetic_experiment

    return write_synthetic_experiment(
        tmp_path_factory.mktemp("ramp"),
        rig=rig,
        duration=4.0,
        offset=0.1111,
        seed=2,
        lighting_ramp=(0.95, 0.8, 0.6),
    )


@pytest.fixture(scope="session")
def measured(experiment: Any) -> Any:
    """The default measurement of ``experiment``."""
    from sloshlab.vision.measure import measure_experiment

    return measure_experiment(experiment.directory)


@pytest.fixture(scope="session")
def gen2_nominal(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """Generator 2's nominal 640x360 take (2 s, seed 3): curved Bessel surface, sRGB."""
    from sloshlab.vision.synthetic2 import render_experiment

    return render_experiment(
        tmp_path_factory.mktemp("gen2") / "nominal", duration=2.0, seed=3
    )
