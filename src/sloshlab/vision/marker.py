"""ArUco marker detection and marker poses (``marker2cam``), and their pose files.

Frames as in :mod:`sloshlab.vision.cameras`: the marker frame is OpenCV's ArUco frame
(origin at the marker centre, x right, y up, z towards the viewer), ``marker2cam``
maps marker coordinates to camera coordinates.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import CalibrationError, ConfigError, DataFileError, ShapeError
from sloshlab.vision.intrinsics import (
    CameraIntrinsics,
    _cv2,
    _open_storage,
    _read_mat,
    _read_real,
)

__all__ = [
    "MarkerPose",
    "detect_marker",
    "estimate_marker_pose",
    "make_marker_detector",
    "marker_object_points",
    "read_marker_pose",
    "write_marker_pose",
]


def marker_object_points(size: float) -> NDArray[np.float64]:
    """Corners of a square marker in its own frame, shape (4, 3) [m].

    Order TL, TR, BR, BL as returned by ``cv2.aruco.ArucoDetector`` and required by
    ``cv2.SOLVEPNP_IPPE_SQUARE``.
    """
    s = float(size) / 2.0
    return np.array([[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]])


def _dictionary(name: str) -> Any:
    cv2 = _cv2()
    key = name.strip().upper()
    if not key.startswith("DICT_") or not hasattr(cv2.aruco, key):
        msg = f"unknown ArUco dictionary {name!r}; expected e.g. 'DICT_6X6_250'"
        raise ConfigError(msg)
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, key))


def make_marker_detector(dictionary: str) -> Any:
    """Build a ``cv2.aruco.ArucoDetector`` with sub-pixel corner refinement."""
    cv2 = _cv2()
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(_dictionary(dictionary), params)


def detect_marker(
    gray: NDArray[np.uint8], marker_id: int, *, detector: Any
) -> NDArray[np.float64] | None:
    """Detect one ArUco marker in a grey image.

    Parameters
    ----------
    gray : ndarray, shape (H, W), uint8
        Grey (luma) image.
    marker_id : int
        Id of the marker to find.
    detector : cv2.aruco.ArucoDetector
        From :func:`make_marker_detector`.

    Returns
    -------
    corners : ndarray, shape (4, 2), or None
        Corner pixels TL, TR, BR, BL [px], or None if the marker is not seen.
    """
    corners, ids, _ = detector.detectMarkers(gray)
    if ids is None:
        return None
    for c, i in zip(corners, np.asarray(ids).ravel(), strict=True):
        if int(i) == int(marker_id):
            return np.asarray(c, dtype=np.float64).reshape(4, 2)
    return None


@dataclass(frozen=True)
class MarkerPose:
    """Pose of the marker in one camera, from frames at rest.

    Attributes
    ----------
    marker2cam : ndarray, shape (4, 4)
        Marker-to-camera transform [m].
    reprojection_error : float
        RMS distance between the averaged detected corners and the corners projected
        with the pose [px].
    corner_scatter : float
        RMS deviation of the per-frame corners from their average [px]; large values mean
        the camera or the marker moved during the "rest" frames.
    n_frames : int
        Number of frames in which the marker was detected and averaged.
    corners : ndarray, shape (4, 2)
        The averaged corners [px].
    """

    marker2cam: NDArray[np.float64]
    reprojection_error: float
    corner_scatter: float
    n_frames: int
    corners: NDArray[np.float64] = field(repr=False)

    @property
    def cam2marker(self) -> NDArray[np.float64]:
        """Camera-to-marker transform, shape (4, 4) [m]."""
        from sloshlab.frames import invert_transforms

        return invert_transforms(self.marker2cam)


def _solve_square(
    corners: NDArray[np.float64], intr: CameraIntrinsics, size: float
) -> NDArray[np.float64]:
    cv2 = _cv2()
    obj = marker_object_points(size)
    xy = intr.normalize(corners)
    ok, rvec, tvec = cv2.solvePnP(
        obj, xy.reshape(4, 1, 2), np.eye(3), None, flags=cv2.SOLVEPNP_IPPE_SQUARE
    )
    if not ok:
        msg = "solvePnP (IPPE_SQUARE) failed on the marker corners"
        raise CalibrationError(msg)
    R, _ = cv2.Rodrigues(rvec)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(tvec).ravel()
    return T


def estimate_marker_pose(
    frames: Iterable[NDArray[np.uint8]],
    intr: CameraIntrinsics,
    *,
    dictionary: str,
    marker_id: int,
    size: float,
    source: str = "video",
    min_frames: int = 3,
) -> MarkerPose:
    """Estimate a camera's pose from an ArUco marker seen in frames at rest.

    The corners are detected in every frame, averaged (median) over the frames, and the
    pose solved once with ``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)`` on the undistorted
    corners (so pinhole and fisheye lenses are handled alike).

    Parameters
    ----------
    frames : iterable of ndarray, shape (H, W), uint8
        Grey frames at rest.
    intr : CameraIntrinsics
        The camera's intrinsics.
    dictionary : str
        ArUco dictionary name, e.g. ``"DICT_6X6_250"``.
    marker_id : int
        Marker id.
    size : float
        Side length of the black square [m].
    source : str, optional
        Name used in error messages (e.g. the video path).
    min_frames : int, optional
        Minimum number of frames with a detection.

    Returns
    -------
    MarkerPose

    Raises
    ------
    CalibrationError
        If the marker is found in fewer than ``min_frames`` frames.
    """
    if not size > 0:
        msg = f"marker size must be > 0 m, got {size}"
        raise ConfigError(msg)
    det = make_marker_detector(dictionary)
    found: list[NDArray[np.float64]] = []
    n_seen = 0
    for gray in frames:
        n_seen += 1
        c = None
        if found:
            # search near the last detection first (a crop is ~20x cheaper at 1080p)
            lo = found[-1].min(axis=0)
            hi = found[-1].max(axis=0)
            m = float((hi - lo).max())
            x0, y0 = (int(max(0, v - m)) for v in lo)
            x1 = int(min(gray.shape[1], hi[0] + m + 1))
            y1 = int(min(gray.shape[0], hi[1] + m + 1))
            c = detect_marker(
                np.ascontiguousarray(gray[y0:y1, x0:x1]), marker_id, detector=det
            )
            if c is not None:
                c = c + np.array([x0, y0], dtype=np.float64)
        if c is None:
            c = detect_marker(gray, marker_id, detector=det)
        if c is not None:
            found.append(c)
    if len(found) < min_frames:
        msg = (
            f"{source}: ArUco marker id {marker_id} ({dictionary}) found in "
            f"{len(found)} of {n_seen} rest frames; need at least {min_frames}"
        )
        raise CalibrationError(msg)
    stack = np.stack(found)
    corners = np.median(stack, axis=0)
    scatter = float(np.sqrt(np.mean(np.sum((stack - corners) ** 2, axis=-1))))
    T = _solve_square(corners, intr, size)
    obj_cam = marker_object_points(size) @ T[:3, :3].T + T[:3, 3]
    reproj = intr.project(obj_cam)
    err = float(np.sqrt(np.mean(np.sum((reproj - corners) ** 2, axis=-1))))
    return MarkerPose(T, err, scatter, len(found), corners)


def write_marker_pose(path: str | Path, pose: MarkerPose) -> None:
    """Write a marker pose (``marker2cam`` and its quality) to an OpenCV YAML file."""
    cv2 = _cv2()
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if not fs.isOpened():
        msg = f"cannot open {path} for writing"
        raise DataFileError(msg)
    try:
        fs.write("marker2cam", pose.marker2cam)
        fs.write("reprojection_error_px", float(pose.reprojection_error))
        fs.write("corner_scatter_px", float(pose.corner_scatter))
        fs.write("n_frames", int(pose.n_frames))
        fs.write("corners_px", pose.corners)
    finally:
        fs.release()


def read_marker_pose(path: str | Path) -> MarkerPose:
    """Read a marker pose written by :func:`write_marker_pose`."""
    from sloshlab._validation import check_transforms

    fs = _open_storage(path)
    try:
        T = _read_mat(fs, path, "marker2cam")
        err = _read_real(fs, path, "reprojection_error_px", required=False)
        sc = _read_real(fs, path, "corner_scatter_px", required=False)
        n = _read_real(fs, path, "n_frames", required=False)
        corners = _read_mat(fs, path, "corners_px", required=False)
    finally:
        fs.release()
    try:
        T = check_transforms(T, name=f"{path}: marker2cam")
    except ShapeError as err_:
        raise DataFileError(str(err_)) from err_
    return MarkerPose(
        T,
        float("nan") if err is None else err,
        float("nan") if sc is None else sc,
        int(n or 0),
        np.zeros((4, 2)) if corners is None else corners.reshape(4, 2),
    )
