"""Two-camera triangulation and the lab's pixel tracks.

The lab's MATLAB pipeline (``Sloshing_Detection.m``) saves, per experiment, the highest
liquid pixel of each GoPro (``peaks_L``, ``peaks_R``: 1-based MATLAB pixel indices of the
distorted full frame) and the point triangulated from them (``world_points``, mm, ArUco
frame with Y up). This module reads those tracks, triangulates them the way MATLAB's
``undistortPoints`` + ``triangulate`` do (linear DLT on undistorted coordinates, with
``P = K [R | t]`` from the marker pose), and recovers the camera poses that a set of
triangulated points was made with when the pose file is not known
(:func:`resect_stereo`).

Frames and units: ``marker2cam`` maps marker coordinates to camera coordinates
(``x_cam = R x_marker + t``, the lab's ``rigidtform3d``), metres; pixels are OpenCV
0-based (pixel centre of the top-left pixel at (0, 0)).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import CalibrationError, DataFileError, ShapeError
from sloshlab.tables import read_table
from sloshlab.vision.cameras import CameraIntrinsics

__all__ = [
    "LabCalibration",
    "PeakTrack",
    "PixelTrack",
    "PoseFit",
    "StereoPoints",
    "rank_pose_pairs",
    "read_lab_calibration",
    "read_peak_track",
    "read_pixel_track",
    "resect_stereo",
    "triangulate_dlt",
]


def _cv2() -> Any:
    return require("cv2", extra="vision", purpose="sloshlab.vision.stereo")


# ------------------------------------------------------------------ lab files


@dataclass(frozen=True)
class LabCalibration:
    """The lab's GoPro intrinsics and ArUco pose pairs.

    Attributes
    ----------
    intrinsics : CameraIntrinsics
        One intrinsics set (the right GoPro's), used for both cameras as the lab does;
        OpenCV 0-based principal point.
    poses : dict of str to (ndarray, ndarray)
        Pose file name (e.g. ``"poses_aruco_1.mat"``) to ``(marker2cam_left,
        marker2cam_right)``, each shape (4, 4), translation in metres.
    """

    intrinsics: CameraIntrinsics
    poses: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]


def _pose(entry: Any, path: Path, where: str) -> NDArray[np.float64]:
    try:
        R = np.asarray(entry["R"], dtype=np.float64)
        t = np.asarray(entry["t_mm"], dtype=np.float64) * 1e-3
    except (KeyError, TypeError, ValueError) as err:
        msg = f"{path}: {where} needs R (3x3) and t_mm (3 numbers)"
        raise DataFileError(msg) from err
    if (
        R.shape != (3, 3)
        or t.shape != (3,)
        or not (np.isfinite(R).all() and np.isfinite(t).all())
    ):
        msg = f"{path}: {where} needs a finite R (3x3) and t_mm (3), got {R.shape}, {t.shape}"
        raise DataFileError(msg)
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-4 or np.linalg.det(R) < 0:
        msg = f"{path}: {where}.R is not a rotation matrix"
        raise DataFileError(msg)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def read_lab_calibration(path: str | Path) -> LabCalibration:
    """Read the lab's JSON extract of the GoPro calibration and ArUco pose files.

    Parameters
    ----------
    path : str or Path
        ``calibration/gopro_intrinsics_and_aruco_poses.json`` of the lab data set: K in
        MATLAB's 1-based convention, ``RadialDistortion`` (k1, k2),
        ``TangentialDistortion`` (p1, p2), ``ImageSize_rows_cols`` and, under a key
        starting with ``aruco_poses``, one ``{poses_L, poses_R}`` entry per pose file.

    Returns
    -------
    LabCalibration

    Raises
    ------
    DataFileError
        Missing file or key, malformed matrix; the message names the file and the key.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError as err:
        msg = f"calibration file {p} does not exist"
        raise DataFileError(msg) from err
    except json.JSONDecodeError as err:
        msg = f"{p} is not valid JSON: {err}"
        raise DataFileError(msg) from err
    k_key = next((k for k in data if str(k).startswith("K_matlab")), None)
    pose_key = next((k for k in data if str(k).startswith("aruco_poses")), None)
    for key, what in ((k_key, "K_matlab..."), (pose_key, "aruco_poses...")):
        if key is None:
            msg = f"{p}: missing key {what}"
            raise DataFileError(msg)
    try:
        K = np.asarray(data[k_key], dtype=np.float64)
        k1, k2 = (float(v) for v in data["RadialDistortion"])
        p1, p2 = (float(v) for v in data.get("TangentialDistortion", (0.0, 0.0)))
        rows, cols = (int(v) for v in data["ImageSize_rows_cols"])
    except (KeyError, TypeError, ValueError) as err:
        msg = f"{p}: needs RadialDistortion (2), ImageSize_rows_cols (2) and a 3x3 K ({err})"
        raise DataFileError(msg) from err
    if K.shape != (3, 3):
        msg = f"{p}: {k_key} must be 3x3, got shape {K.shape}"
        raise DataFileError(msg)
    K = K.copy()
    K[0, 2] -= 1.0  # MATLAB's first pixel centre is (1, 1), OpenCV's (0, 0)
    K[1, 2] -= 1.0
    try:
        intr = CameraIntrinsics(K, np.array([k1, k2, p1, p2, 0.0]), cols, rows)
    except ShapeError as err:
        msg = f"{p}: {err}"
        raise DataFileError(msg) from err
    poses = {}
    for name, entry in dict(data[pose_key]).items():
        short = Path(str(name)).name
        if (
            not isinstance(entry, Mapping)
            or "poses_L" not in entry
            or "poses_R" not in entry
        ):
            msg = f"{p}: pose entry {name} needs poses_L and poses_R"
            raise DataFileError(msg)
        poses[short] = (
            _pose(entry["poses_L"], p, f"{name}.poses_L"),
            _pose(entry["poses_R"], p, f"{name}.poses_R"),
        )
    if not poses:
        msg = f"{p}: {pose_key} holds no pose files"
        raise DataFileError(msg)
    return LabCalibration(intr, poses)


def _read_rows(path: Path, columns: tuple[str, ...]) -> NDArray[np.float64]:
    table = read_table(path, sep=",", header="required")
    return table.numbers(table.index(columns))


@dataclass(frozen=True)
class PixelTrack:
    """Peak pixel of each camera per frame (OpenCV 0-based full-frame pixels).

    Attributes
    ----------
    frame : ndarray of int, shape (n,)
        Frame index (0-based).
    left, right : ndarray, shape (n, 2)
        ``(u, v)`` [px] of the left and right camera's peak pixel, distorted image.
    """

    frame: NDArray[np.int64]
    left: NDArray[np.float64]
    right: NDArray[np.float64]


def read_pixel_track(path: str | Path) -> PixelTrack:
    """Read a lab ``*_pixels.csv`` (``frame, uL_col_px, vL_row_px, uR_col_px, vR_row_px``).

    The file's pixel indices are MATLAB's (1-based); they are returned 0-based.

    Raises
    ------
    DataFileError
        Missing column, a non-numeric cell (row and column named), a pixel index below 1.
    """
    p = Path(path)
    a = _read_rows(p, ("frame", "uL_col_px", "vL_row_px", "uR_col_px", "vR_row_px"))
    bad = np.argwhere(a[:, 1:] < 1.0)
    if bad.size:
        r, c = bad[0]
        msg = f"{p}: row {r + 2}: pixel index {a[r, c + 1]:g} < 1 (indices are 1-based)"
        raise DataFileError(msg)
    return PixelTrack(a[:, 0].astype(np.int64), a[:, 1:3] - 1.0, a[:, 3:5] - 1.0)


@dataclass(frozen=True)
class PeakTrack:
    """The lab's triangulated peak per frame (``*_peak3d.csv``), in SI units.

    Attributes
    ----------
    frame : ndarray of int, shape (n,)
    points : ndarray, shape (n, 3)
        Peak in the ArUco marker frame (Y up) [m].
    eta : ndarray, shape (n,)
        ``Y - Y(first frame)`` [m], as the lab defines it.
    """

    frame: NDArray[np.int64]
    points: NDArray[np.float64]
    eta: NDArray[np.float64]


def read_peak_track(path: str | Path) -> PeakTrack:
    """Read a lab ``*_peak3d.csv`` (``X_aruco_mm, Y_aruco_up_mm, Z_aruco_mm, eta_mm``) in metres."""
    p = Path(path)
    a = _read_rows(p, ("frame", "X_aruco_mm", "Y_aruco_up_mm", "Z_aruco_mm", "eta_mm"))
    return PeakTrack(a[:, 0].astype(np.int64), a[:, 1:4] * 1e-3, a[:, 4] * 1e-3)


# --------------------------------------------------------------- triangulation


@dataclass(frozen=True)
class StereoPoints:
    """Points triangulated from two cameras.

    Attributes
    ----------
    points : ndarray, shape (n, 3)
        Marker-frame points [m].
    reprojection : ndarray, shape (n, 2)
        Reprojection error of each point in the left and right image [px]; it grows with
        the distance between the two rays (non-corresponding pixels).
    """

    points: NDArray[np.float64]
    reprojection: NDArray[np.float64]


def _check_pixels(uv: npt.ArrayLike, name: str) -> NDArray[np.float64]:
    a = np.asarray(uv, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2:
        msg = f"{name} pixels must have shape (n, 2), got {a.shape}"
        raise ShapeError(msg)
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        msg = f"{name} pixels: sample {int(bad[0])} is not finite"
        raise ShapeError(msg)
    return a


def _dlt(
    xy_l: NDArray[np.float64],
    xy_r: NDArray[np.float64],
    T_l: NDArray[np.float64],
    T_r: NDArray[np.float64],
) -> NDArray[np.float64]:
    cv2 = _cv2()
    X = cv2.triangulatePoints(
        T_l[:3], T_r[:3], np.ascontiguousarray(xy_l.T), np.ascontiguousarray(xy_r.T)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray((X[:3] / X[3]).T, dtype=np.float64)


def triangulate_dlt(
    intr_left: CameraIntrinsics,
    intr_right: CameraIntrinsics,
    marker2cam_left: npt.ArrayLike,
    marker2cam_right: npt.ArrayLike,
    uv_left: npt.ArrayLike,
    uv_right: npt.ArrayLike,
    *,
    length_unit: float = 1e-3,
) -> StereoPoints:
    """Triangulate pixel pairs by linear DLT, as MATLAB's ``triangulate`` does.

    Parameters
    ----------
    intr_left, intr_right : CameraIntrinsics
        Lens models (distortion removed before the DLT).
    marker2cam_left, marker2cam_right : array-like, shape (4, 4)
        Marker-to-camera transforms [m].
    uv_left, uv_right : array-like, shape (n, 2)
        Corresponding pixels, OpenCV 0-based [px].
    length_unit : float
        Unit of the translations inside the DLT [m] (default 1 mm). The DLT minimises an
        algebraic error whose weighting depends on this unit, so the point found for two
        rays that do not meet (the highest pixels of two cameras) changes with it; the
        lab's MATLAB pipeline worked in millimetres. Exact correspondences do not depend
        on it.

    Returns
    -------
    StereoPoints
    """
    ul = _check_pixels(uv_left, "left")
    ur = _check_pixels(uv_right, "right")
    if ul.shape != ur.shape:
        msg = f"left and right pixels differ in shape: {ul.shape} vs {ur.shape}"
        raise ShapeError(msg)
    Tl = np.asarray(marker2cam_left, dtype=np.float64)
    Tr = np.asarray(marker2cam_right, dtype=np.float64)
    for T, name in ((Tl, "left"), (Tr, "right")):
        if T.shape != (4, 4) or not np.isfinite(T).all():
            msg = f"marker2cam_{name} must be a finite (4, 4) transform, got {T.shape}"
            raise ShapeError(msg)
    if not (np.isfinite(length_unit) and length_unit > 0):
        msg = f"length_unit must be a positive length [m], got {length_unit!r}"
        raise ShapeError(msg)
    S = np.diag([1.0, 1.0, 1.0, 1.0 / length_unit])  # [R | t / unit] acts on X / unit
    pts = _dlt(intr_left.normalize(ul), intr_right.normalize(ur), Tl @ S, Tr @ S)
    pts = pts * length_unit
    rep = np.empty((ul.shape[0], 2))
    for k, (intr, T, uv) in enumerate(((intr_left, Tl, ul), (intr_right, Tr, ur))):
        pc = pts @ T[:3, :3].T + T[:3, 3]
        rep[:, k] = np.linalg.norm(intr.project(pc) - uv, axis=1)
    return StereoPoints(pts, rep)


# ------------------------------------------------------------ pose recovery


@dataclass(frozen=True)
class PoseFit:
    """Camera poses recovered from triangulated points (:func:`resect_stereo`).

    Attributes
    ----------
    marker2cam_left, marker2cam_right : ndarray, shape (4, 4)
        Recovered marker-to-camera transforms [m].
    rms : float
        RMS distance between the re-triangulated and the given points [m].
    """

    marker2cam_left: NDArray[np.float64]
    marker2cam_right: NDArray[np.float64]
    rms: float

    @property
    def baseline(self) -> float:
        """Distance between the two camera centres [m]."""
        c = [
            -T[:3, :3].T @ T[:3, 3]
            for T in (self.marker2cam_left, self.marker2cam_right)
        ]
        return float(np.linalg.norm(c[0] - c[1]))


def _transform(
    rvec: NDArray[np.float64], tvec: NDArray[np.float64]
) -> NDArray[np.float64]:
    cv2 = _cv2()
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.ascontiguousarray(rvec))[0]
    T[:3, 3] = tvec
    return T


def resect_stereo(
    intr_left: CameraIntrinsics,
    intr_right: CameraIntrinsics,
    uv_left: npt.ArrayLike,
    uv_right: npt.ArrayLike,
    points: npt.ArrayLike,
    *,
    tolerance: float = 1e-4,
) -> PoseFit:
    """Recover the two camera poses that triangulated ``points`` from the pixel pairs.

    Each camera is first located alone (RANSAC PnP of the points against its pixels;
    approximate, because a DLT point of two non-corresponding rays does not reproject
    exactly), then both poses are refined together so that the DLT triangulation of the
    pixels reproduces the points (12 parameters, least squares).

    Parameters
    ----------
    intr_left, intr_right : CameraIntrinsics
    uv_left, uv_right : array-like, shape (n, 2)
        Pixels (0-based) [px], n >= 6.
    points : array-like, shape (n, 3)
        The triangulated points [m] in the frame the poses should map from.
    tolerance : float
        Largest acceptable RMS point distance after the fit [m].

    Returns
    -------
    PoseFit

    Raises
    ------
    CalibrationError
        PnP fails or the refined poses still miss the points by more than ``tolerance``.
    """
    cv2 = _cv2()
    from scipy.optimize import least_squares

    ul = _check_pixels(uv_left, "left")
    ur = _check_pixels(uv_right, "right")
    X = np.asarray(points, dtype=np.float64)
    if X.shape != (ul.shape[0], 3) or ur.shape != ul.shape or ul.shape[0] < 6:
        msg = (
            f"resect_stereo needs n >= 6 pixel pairs and points (n, 3); got "
            f"{ul.shape}, {ur.shape}, {X.shape}"
        )
        raise ShapeError(msg)
    # solved in millimetres: residuals of order 1, well inside least_squares' tolerances
    Xmm = np.ascontiguousarray(X * 1e3)
    xy_l, xy_r = intr_left.normalize(ul), intr_right.normalize(ur)

    def resid(x: NDArray[np.float64]) -> NDArray[np.float64]:
        P = _dlt(xy_l, xy_r, _transform(x[:3], x[3:6]), _transform(x[6:9], x[9:12]))
        return np.nan_to_num((P - Xmm).ravel(), nan=1e3)

    # The problem is poorly conditioned (peaks near one height), so start from several
    # PnP solutions (RANSAC thresholds) and keep the best refinement.
    scale = np.r_[[1e-2] * 3, [1.0] * 3, [1e-2] * 3, [1.0] * 3]
    best: Any = None
    for thr in (1.0, 2.0, 3.0, 5.0, 8.0):
        x0: list[float] = []
        for intr, uv in ((intr_left, ul), (intr_right, ur)):
            ok, rv, tv, inl = cv2.solvePnPRansac(
                Xmm,
                np.ascontiguousarray(uv),
                intr.camera_matrix,
                intr.dist_coeffs,
                reprojectionError=thr,
                iterationsCount=200,
            )
            if not ok or inl is None or len(inl) < 6:
                break
            x0.extend([*rv.ravel(), *tv.ravel()])
        if len(x0) != 12:
            continue
        r = least_squares(resid, np.asarray(x0), x_scale=scale, max_nfev=4000)
        if best is None or r.cost < best.cost:
            best = r
    if best is None:
        msg = "resect_stereo: the cameras could not be located from the points (PnP failed)"
        raise CalibrationError(msg)
    r = best
    rms = float(np.sqrt(np.mean(resid(r.x) ** 2) * 3)) * 1e-3
    if not np.isfinite(rms) or rms > tolerance:
        msg = (
            f"resect_stereo: the best poses reproduce the points only to "
            f"{rms * 1e3:.3f} mm RMS (> {tolerance * 1e3:.3f} mm)"
        )
        raise CalibrationError(msg)
    return PoseFit(
        _transform(r.x[:3], r.x[3:6] * 1e-3),
        _transform(r.x[6:9], r.x[9:12] * 1e-3),
        rms,
    )


def rank_pose_pairs(
    calibration: LabCalibration,
    pixels: PixelTrack,
    peaks: PeakTrack,
    *,
    vertical: int = 1,
) -> list[tuple[str, float]]:
    """Rank the calibration's pose files by how well they reproduce the lab's eta.

    Parameters
    ----------
    calibration : LabCalibration
    pixels : PixelTrack
    peaks : PeakTrack
        Same frames as ``pixels``.
    vertical : int
        Marker axis that points up (1: the lab's Y).

    Returns
    -------
    list of (str, float)
        ``(pose file, eta RMS residual [m])``, best first; eta is re-referenced to the
        first frame as the lab does.
    """
    if pixels.frame.shape != peaks.frame.shape or np.any(pixels.frame != peaks.frame):
        msg = "pixel and peak tracks do not cover the same frames"
        raise DataFileError(msg)
    intr = calibration.intrinsics
    out = []
    for name, (Tl, Tr) in calibration.poses.items():
        P = triangulate_dlt(intr, intr, Tl, Tr, pixels.left, pixels.right).points
        eta = P[:, vertical] - P[0, vertical]
        out.append((name, float(np.sqrt(np.mean((eta - peaks.eta) ** 2)))))
    return sorted(out, key=lambda item: item[1])
