"""Camera intrinsics (pinhole/fisheye): projection, rays, OpenCV YAML files.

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
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import ConfigError, DataFileError, ShapeError

__all__ = ["CameraIntrinsics", "read_intrinsics", "write_intrinsics"]

CameraModelName = Literal["pinhole", "fisheye"]


def _cv2() -> Any:
    return require("cv2", extra="vision", purpose="sloshlab.vision")


@dataclass(frozen=True)
class CameraIntrinsics:
    """Intrinsics of one camera (OpenCV pinhole or fisheye model).

    Parameters
    ----------
    camera_matrix : ndarray, shape (3, 3)
        ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` [px], OpenCV 0-based pixel centres.
    dist_coeffs : ndarray, shape (n,)
        Distortion coefficients: ``(k1, k2, p1, p2[, k3, ...])`` for ``"pinhole"``,
        ``(k1, k2, k3, k4)`` for ``"fisheye"``.
    width, height : int
        Image size [px] the calibration is valid for.
    model : {"pinhole", "fisheye"}
        Lens model.
    rms : float or None
        RMS reprojection error of the calibration [px], if known.
    """

    camera_matrix: NDArray[np.float64]
    dist_coeffs: NDArray[np.float64]
    width: int
    height: int
    model: CameraModelName = "pinhole"
    rms: float | None = None

    def __post_init__(self) -> None:
        K = np.asarray(self.camera_matrix, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            msg = f"camera_matrix must be a finite 3x3 matrix, got shape {K.shape}"
            raise ShapeError(msg)
        if K[0, 0] <= 0 or K[1, 1] <= 0 or abs(K[2, 2] - 1.0) > 1e-9:
            msg = (
                f"camera_matrix must have fx, fy > 0 and K[2, 2] = 1, got {K.tolist()}"
            )
            raise ShapeError(msg)
        D = np.asarray(self.dist_coeffs, dtype=np.float64).ravel()
        if self.model not in ("pinhole", "fisheye"):
            msg = f"camera model must be 'pinhole' or 'fisheye', got {self.model!r}"
            raise ConfigError(msg)
        if self.model == "fisheye" and D.size != 4:
            msg = f"fisheye model needs 4 distortion coefficients, got {D.size}"
            raise ShapeError(msg)
        if self.model == "pinhole" and D.size not in (0, 4, 5, 8, 12, 14):
            msg = f"pinhole model needs 0, 4, 5, 8, 12 or 14 coefficients, got {D.size}"
            raise ShapeError(msg)
        if not np.all(np.isfinite(D)):
            msg = "distortion_coefficients contain a non-finite value"
            raise ShapeError(msg)
        if int(self.width) <= 0 or int(self.height) <= 0:
            msg = f"image size must be positive, got {self.width}x{self.height}"
            raise ShapeError(msg)
        object.__setattr__(self, "camera_matrix", K)
        object.__setattr__(self, "dist_coeffs", D)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    @property
    def size(self) -> tuple[int, int]:
        """Image size ``(width, height)`` [px]."""
        return (self.width, self.height)

    def scaled(self, width: int, height: int) -> CameraIntrinsics:
        """Return the intrinsics of the same lens at another image resolution.

        Pixel centres are mapped as ``u' = (u + 0.5) * sx - 0.5``; distortion (defined on
        normalised coordinates) is unchanged.
        """
        sx, sy = width / self.width, height / self.height
        K = self.camera_matrix.copy()
        K[0, 0] *= sx
        K[1, 1] *= sy
        K[0, 1] *= sx
        K[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
        K[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
        return CameraIntrinsics(K, self.dist_coeffs.copy(), width, height, self.model)

    def normalize(self, pixels: npt.ArrayLike) -> NDArray[np.float64]:
        """Undistort pixels to normalised image coordinates ``(x/z, y/z)``.

        Parameters
        ----------
        pixels : array-like, shape (..., 2)
            Pixel coordinates ``(u, v)`` [px].

        Returns
        -------
        xy : ndarray, shape (..., 2)
            Normalised coordinates on the plane z = 1 of the camera frame.
        """
        cv2 = _cv2()
        p = np.asarray(pixels, dtype=np.float64)
        flat = np.ascontiguousarray(p.reshape(-1, 1, 2))
        if flat.shape[0] == 0:
            return np.zeros(p.shape)
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-10)
        if self.model == "fisheye":
            out = cv2.fisheye.undistortPoints(
                flat, self.camera_matrix, self.dist_coeffs, criteria=crit
            )
        else:
            out = cv2.undistortPoints(
                flat, self.camera_matrix, self.dist_coeffs, None, None, None, crit
            )
        return np.asarray(out, dtype=np.float64).reshape(p.shape)

    def rays(self, pixels: npt.ArrayLike) -> NDArray[np.float64]:
        """Return unit ray directions in the camera frame, shape ``(..., 3)``, for pixels ``(..., 2)``."""
        xy = self.normalize(pixels)
        d = np.concatenate([xy, np.ones((*xy.shape[:-1], 1))], axis=-1)
        return np.asarray(
            d / np.linalg.norm(d, axis=-1, keepdims=True), dtype=np.float64
        )

    def project(self, points_cam: npt.ArrayLike) -> NDArray[np.float64]:
        """Project camera-frame points ``(..., 3)`` [m] to pixels ``(..., 2)`` [px].

        Points must lie in front of the camera (z > 0).
        """
        cv2 = _cv2()
        P = np.asarray(points_cam, dtype=np.float64)
        flat = np.ascontiguousarray(P.reshape(-1, 1, 3))
        if flat.shape[0] == 0:
            return np.zeros((*P.shape[:-1], 2))
        z = np.zeros(3)
        if self.model == "fisheye":
            uv, _ = cv2.fisheye.projectPoints(
                flat, z, z, self.camera_matrix, self.dist_coeffs
            )
        else:
            uv, _ = cv2.projectPoints(flat, z, z, self.camera_matrix, self.dist_coeffs)
        return np.asarray(uv, dtype=np.float64).reshape(*P.shape[:-1], 2)


def write_intrinsics(path: str | Path, intr: CameraIntrinsics) -> None:
    """Write intrinsics to an OpenCV FileStorage YAML file.

    See the module docstring for the node names.
    """
    cv2 = _cv2()
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if not fs.isOpened():
        msg = f"cannot open {path} for writing"
        raise DataFileError(msg)
    try:
        fs.write("model", intr.model)
        fs.write("image_width", intr.width)
        fs.write("image_height", intr.height)
        fs.write("camera_matrix", intr.camera_matrix)
        fs.write("distortion_coefficients", intr.dist_coeffs.reshape(1, -1))
        if intr.rms is not None:
            fs.write("rms", float(intr.rms))
    finally:
        fs.release()


def _open_storage(path: str | Path) -> Any:
    cv2 = _cv2()
    p = Path(path)
    if not p.is_file():
        msg = f"calibration file {p} does not exist"
        raise DataFileError(msg)
    try:
        fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
    except cv2.error as err:
        msg = f"{p} is not an OpenCV FileStorage YAML/XML file: {err}"
        raise DataFileError(msg) from err
    if not fs.isOpened():
        msg = f"{p} is not an OpenCV FileStorage YAML/XML file"
        raise DataFileError(msg)
    return fs


def _read_mat(fs: Any, path: str | Path, name: str, *, required: bool = True) -> Any:
    node = fs.getNode(name)
    if node.empty():
        if required:
            msg = f"{path}: missing node {name!r}"
            raise DataFileError(msg)
        return None
    m = node.mat()
    if m is None:
        msg = f"{path}: node {name!r} is not an OpenCV matrix (!!opencv-matrix)"
        raise DataFileError(msg)
    return np.asarray(m, dtype=np.float64)


def _read_real(
    fs: Any, path: str | Path, name: str, *, required: bool = True
) -> float | None:
    node = fs.getNode(name)
    if node.empty():
        if required:
            msg = f"{path}: missing node {name!r}"
            raise DataFileError(msg)
        return None
    if not (node.isInt() or node.isReal()):
        msg = f"{path}: node {name!r} must be a number"
        raise DataFileError(msg)
    return float(node.real())


def read_intrinsics(path: str | Path) -> CameraIntrinsics:
    """Read intrinsics from an OpenCV FileStorage YAML file.

    Raises
    ------
    DataFileError
        If the file is missing, not a FileStorage file, lacks a node or holds invalid
        values (the message names the file and the node).
    """
    fs = _open_storage(path)
    try:
        K = _read_mat(fs, path, "camera_matrix")
        D = _read_mat(fs, path, "distortion_coefficients")
        w = _read_real(fs, path, "image_width")
        h = _read_real(fs, path, "image_height")
        rms = _read_real(fs, path, "rms", required=False)
        node = fs.getNode("model")
        model = "pinhole" if node.empty() else str(node.string()).strip().lower()
    finally:
        fs.release()
    try:
        return CameraIntrinsics(K, D.ravel(), int(w or 0), int(h or 0), model, rms)  # type: ignore[arg-type]
    except (ShapeError, ConfigError) as err:
        msg = f"{path}: {err}"
        raise DataFileError(msg) from err
