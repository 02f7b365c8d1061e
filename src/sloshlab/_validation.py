"""Input validation at public boundaries (coerce, check shape and finiteness).

The checks return float64 arrays. Library internals call the ``_impl`` functions that
skip these checks.
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ShapeError

__all__ = ["check_finite", "check_joints", "check_quaternions", "check_transforms"]

#: Tolerance on ``R^T R = I`` and ``det R = 1`` for rotation matrices.
ROTATION_TOL = 1e-6
#: Tolerance on the norm of unit quaternions.
QUATERNION_TOL = 1e-6


def _first_bad(mask: NDArray[np.bool_]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def _rotation_defect(
    R: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``max |R^T R - I|`` and ``det R`` from the column dot products (no matmul)."""
    c0, c1, c2 = R[..., :, 0], R[..., :, 1], R[..., :, 2]

    def dot(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]

    ortho = np.maximum.reduce(
        [
            np.abs(dot(c0, c0) - 1.0),
            np.abs(dot(c1, c1) - 1.0),
            np.abs(dot(c2, c2) - 1.0),
            np.abs(dot(c0, c1)),
            np.abs(dot(c0, c2)),
            np.abs(dot(c1, c2)),
        ]
    )
    cross = np.stack(
        [
            c1[..., 1] * c2[..., 2] - c1[..., 2] * c2[..., 1],
            c1[..., 2] * c2[..., 0] - c1[..., 0] * c2[..., 2],
            c1[..., 0] * c2[..., 1] - c1[..., 1] * c2[..., 0],
        ],
        axis=-1,
    )
    return np.asarray(ortho, dtype=np.float64), dot(c0, cross)


def check_finite(x: npt.ArrayLike, *, name: str = "array") -> NDArray[np.float64]:
    """Coerce to float64 and refuse NaN or infinity, naming the first bad element."""
    arr = np.asarray(x, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if bad.any():
        where = _first_bad(bad)
        msg = f"{name} contains a non-finite value {arr[where]} at index {where}"
        raise ShapeError(msg)
    return arr


def check_joints(q: npt.ArrayLike, *, name: str = "joint array") -> NDArray[np.float64]:
    """Check a joint array of shape ``(..., 6)``.

    Parameters
    ----------
    q : array-like, shape (..., 6)
        Joint values [rad].
    name : str, optional
        Name used in error messages.

    Returns
    -------
    q : ndarray, shape (..., 6)
        The joints as float64.

    Raises
    ------
    ShapeError
        If the last dimension is not 6 or a value is not finite.
    """
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 6:
        msg = f"Expected {name} with shape (..., 6), got shape {arr.shape}"
        raise ShapeError(msg)
    return check_finite(arr, name=name)


def check_transforms(
    T: npt.ArrayLike, *, strict: bool = True, name: str = "transform"
) -> NDArray[np.float64]:
    """Check homogeneous transforms of shape ``(..., 4, 4)``.

    Parameters
    ----------
    T : array-like, shape (..., 4, 4)
        Homogeneous transforms [m].
    strict : bool, optional
        If True (default) a rotation that is not orthonormal within ``ROTATION_TOL``
        raises; if False it warns.
    name : str, optional
        Name used in error messages.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)

    Raises
    ------
    ShapeError
        Wrong shape, non-finite values, a bottom row other than ``[0, 0, 0, 1]`` or a
        rotation part that is not a proper rotation.
    """
    arr = np.asarray(T, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        msg = f"Expected {name} with shape (..., 4, 4), got shape {arr.shape}"
        raise ShapeError(msg)
    check_finite(arr, name=name)
    bottom = np.abs(arr[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=-1)
    if (bottom > 1e-12).any():
        where = _first_bad(bottom > 1e-12)
        msg = f"{name} {where} has bottom row {arr[where][3]}; expected [0, 0, 0, 1]"
        raise ShapeError(msg)
    ortho, det = _rotation_defect(arr[..., :3, :3])
    bad = (ortho > ROTATION_TOL) | (np.abs(det - 1.0) > ROTATION_TOL)
    if bad.any():
        where = _first_bad(bad)
        msg = (
            f"{name} {where} has a rotation part that is not a proper rotation "
            f"(|R^T R - I| = {ortho[where]:.2e}, det R = {det[where]:.6f})"
        )
        if strict:
            raise ShapeError(msg)
        warnings.warn(msg, UserWarning, stacklevel=2)
    return arr


def check_quaternions(
    quat: npt.ArrayLike, *, strict: bool = True, name: str = "quaternion"
) -> NDArray[np.float64]:
    """Check unit quaternions ``(x, y, z, w)`` of shape ``(..., 4)``.

    Raises
    ------
    ShapeError
        Wrong shape, non-finite values or a norm off 1 by more than ``QUATERNION_TOL``
        (a warning instead when ``strict`` is False).
    """
    arr = np.asarray(quat, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 4:
        msg = f"Expected {name} with shape (..., 4) in (x, y, z, w) order, got shape {arr.shape}"
        raise ShapeError(msg)
    check_finite(arr, name=name)
    norm = np.linalg.norm(arr, axis=-1)
    bad = np.abs(norm - 1.0) > QUATERNION_TOL
    if bad.any():
        where = _first_bad(bad)
        msg = f"{name} {where} has norm {norm[where]:.9f}; expected a unit quaternion"
        if strict:
            raise ShapeError(msg)
        warnings.warn(msg, UserWarning, stacklevel=2)
    return arr
