"""Intrinsic calibration from ChArUco or chessboard views (OpenCV).

:class:`BoardSpec` describes the target (SI units); :func:`calibrate_intrinsics` returns a
:class:`~sloshlab.vision.intrinsics.CameraIntrinsics` with its RMS reprojection error.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import CalibrationError, ConfigError, DataFileError
from sloshlab.vision.intrinsics import CameraIntrinsics, CameraModelName, _cv2
from sloshlab.vision.marker import _dictionary

__all__ = ["BoardSpec", "board_views_from_files", "calibrate_intrinsics"]


@dataclass(frozen=True)
class BoardSpec:
    """A calibration target.

    Parameters
    ----------
    kind : {"chessboard", "charuco"}
        Target type.
    squares : tuple of int
        Number of squares ``(columns, rows)``. A chessboard of 10x7 squares has 9x6
        inner corners.
    square_size : float
        Side of one square [m].
    marker_size : float, optional
        ChArUco only: side of the markers [m].
    dictionary : str, optional
        ChArUco only: ArUco dictionary name.
    """

    kind: Literal["chessboard", "charuco"]
    squares: tuple[int, int]
    square_size: float
    marker_size: float = 0.0
    dictionary: str = "DICT_4X4_50"

    def __post_init__(self) -> None:
        if self.kind not in ("chessboard", "charuco"):
            msg = f"board kind must be 'chessboard' or 'charuco', got {self.kind!r}"
            raise ConfigError(msg)
        if len(self.squares) != 2 or min(self.squares) < 3:
            msg = f"board needs at least 3x3 squares, got {self.squares}"
            raise ConfigError(msg)
        if not self.square_size > 0:
            msg = f"square_size must be > 0 m, got {self.square_size}"
            raise ConfigError(msg)
        if self.kind == "charuco" and not 0 < self.marker_size < self.square_size:
            msg = (
                f"charuco marker_size must be in (0, square_size={self.square_size}), "
                f"got {self.marker_size}"
            )
            raise ConfigError(msg)

    def charuco_board(self) -> Any:
        """Return the ``cv2.aruco.CharucoBoard`` of this spec."""
        cv2 = _cv2()
        return cv2.aruco.CharucoBoard(
            self.squares,
            self.square_size,
            self.marker_size,
            _dictionary(self.dictionary),
        )

    def chessboard_points(self) -> NDArray[np.float64]:
        """Inner corners of a chessboard in the board frame, shape (n, 3) [m]."""
        nx, ny = self.squares[0] - 1, self.squares[1] - 1
        g = np.mgrid[0:nx, 0:ny].T.reshape(-1, 2).astype(np.float64)
        return np.concatenate([g * self.square_size, np.zeros((g.shape[0], 1))], axis=1)


def _board_points(
    gray: NDArray[np.uint8], board: BoardSpec, charuco: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    cv2 = _cv2()
    if board.kind == "chessboard":
        pattern = (board.squares[0] - 1, board.squares[1] - 1)
        ok, corners = cv2.findChessboardCorners(
            gray,
            pattern,
            flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE,
        )
        if not ok:
            return None
        crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-4)
        corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), crit)
        return board.chessboard_points(), np.asarray(corners, np.float64).reshape(-1, 2)
    ch_c, ch_id, _, _ = charuco.detectBoard(gray)
    if ch_id is None or len(ch_id) < 6:
        return None
    obj, img = charuco.getBoard().matchImagePoints(ch_c, ch_id)
    return (
        np.asarray(obj, np.float64).reshape(-1, 3),
        np.asarray(img, np.float64).reshape(-1, 2),
    )


def calibrate_intrinsics(
    images: Iterable[NDArray[np.uint8]],
    board: BoardSpec,
    *,
    model: CameraModelName = "pinhole",
    min_views: int = 5,
) -> CameraIntrinsics:
    """Calibrate a camera from views of a chessboard or a ChArUco board.

    Parameters
    ----------
    images : iterable of ndarray, shape (H, W) uint8
        Grey views of the board (all the same size).
    board : BoardSpec
        The target.
    model : {"pinhole", "fisheye"}, optional
        Lens model: ``cv2.calibrateCamera`` (k1, k2, p1, p2, k3) or
        ``cv2.fisheye.calibrate`` (k1..k4).
    min_views : int, optional
        Minimum number of views in which the board is found.

    Returns
    -------
    CameraIntrinsics
        With ``rms`` set to the RMS reprojection error [px].

    Raises
    ------
    CalibrationError
        Too few usable views, images of different sizes, or a failed solve.
    """
    cv2 = _cv2()
    charuco = (
        cv2.aruco.CharucoDetector(board.charuco_board())
        if board.kind == "charuco"
        else None
    )
    objs: list[NDArray[np.float64]] = []
    imgs: list[NDArray[np.float64]] = []
    size: tuple[int, int] | None = None
    n_total = 0
    for im in images:
        n_total += 1
        gray = im if im.ndim == 2 else cv2.cvtColor(im, cv2.COLOR_BGR2GRAY)
        s = (gray.shape[1], gray.shape[0])
        if size is None:
            size = s
        elif s != size:
            msg = f"calibration view {n_total - 1} is {s[0]}x{s[1]}, the first was {size[0]}x{size[1]}"
            raise CalibrationError(msg)
        pts = _board_points(gray, board, charuco)
        if pts is not None:
            objs.append(pts[0])
            imgs.append(pts[1])
    if size is None or len(objs) < min_views:
        msg = (
            f"board found in {len(objs)} of {n_total} views; need at least {min_views}"
        )
        raise CalibrationError(msg)
    try:
        if model == "fisheye":
            flags = (
                cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC
                | cv2.fisheye.CALIB_FIX_SKEW
                | cv2.fisheye.CALIB_CHECK_COND
            )
            crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-9)
            rms, K, D, _, _ = cv2.fisheye.calibrate(
                [o.reshape(-1, 1, 3) for o in objs],
                [i.reshape(-1, 1, 2) for i in imgs],
                size,
                np.eye(3),
                np.zeros(4),
                flags=flags,
                criteria=crit,
            )
        elif model == "pinhole":
            rms, K, D, _, _ = cv2.calibrateCamera(
                [o.astype(np.float32) for o in objs],
                [i.astype(np.float32) for i in imgs],
                size,
                None,
                None,
            )
        else:
            msg = f"camera model must be 'pinhole' or 'fisheye', got {model!r}"
            raise ConfigError(msg)
    except cv2.error as err:
        msg = f"OpenCV calibration ({model}) failed on {len(objs)} views: {err}"
        raise CalibrationError(msg) from err
    return CameraIntrinsics(
        np.asarray(K), np.asarray(D).ravel(), size[0], size[1], model, float(rms)
    )


def board_views_from_files(
    paths: Sequence[str | Path], *, every: int = 15
) -> Iterable[NDArray[np.uint8]]:
    """Yield grey views from image files and/or videos (every ``every``-th frame)."""
    cv2 = _cv2()
    from sloshlab.vision.video import iter_gray_frames

    for p in paths:
        path = Path(p)
        if not path.is_file():
            msg = f"calibration input {path} does not exist"
            raise DataFileError(msg)
        im = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if im is not None:
            yield im
            continue
        for k, (_, gray) in enumerate(iter_gray_frames(path)):
            if k % max(1, every) == 0:
                yield gray
