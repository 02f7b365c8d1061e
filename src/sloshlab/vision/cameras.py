"""Camera models, OpenCV YAML calibration files, marker poses and calibration.

Conventions
-----------
* Pixel coordinates are OpenCV's: 0-based, ``(u, v)`` = (column, row), the centre of
  the top-left pixel is ``(0, 0)``. MATLAB's 1-based calibrations must have 1 subtracted
  from ``cx`` and ``cy`` before use.
* A camera frame is OpenCV's: x right, y down, z forward (optical axis).
* ``marker2cam`` maps marker coordinates to camera coordinates,
  ``x_cam = R @ x_marker + t``. The marker frame is OpenCV's ArUco frame: origin at the
  marker centre, x to the right, y up (towards the top edge of the printed marker), z out
  of the marker towards the viewer.

The intrinsics file is an OpenCV FileStorage YAML with the nodes ``camera_matrix`` (3x3),
``distortion_coefficients`` (``(k1, k2, p1, p2[, k3...])`` for ``pinhole``, ``(k1..k4)``
for ``fisheye``), ``image_width``, ``image_height`` and optionally ``model`` and ``rms``.

The code lives in :mod:`~sloshlab.vision.intrinsics` (camera model and its files),
:mod:`~sloshlab.vision.marker` (ArUco detection and marker poses) and
:mod:`~sloshlab.vision.calibration` (board calibration); this module re-exports them.
"""

from __future__ import annotations

from sloshlab.vision.calibration import (
    BoardSpec,
    board_views_from_files,
    calibrate_intrinsics,
)
from sloshlab.vision.intrinsics import (
    CameraIntrinsics,
    CameraModelName,
    read_intrinsics,
    write_intrinsics,
)
from sloshlab.vision.marker import (
    MarkerPose,
    detect_marker,
    estimate_marker_pose,
    make_marker_detector,
    marker_object_points,
    read_marker_pose,
    write_marker_pose,
)

__all__ = [
    "BoardSpec",
    "CameraIntrinsics",
    "CameraModelName",
    "MarkerPose",
    "board_views_from_files",
    "calibrate_intrinsics",
    "detect_marker",
    "estimate_marker_pose",
    "make_marker_detector",
    "marker_object_points",
    "read_intrinsics",
    "read_marker_pose",
    "write_intrinsics",
    "write_marker_pose",
]
