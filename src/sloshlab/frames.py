"""SE(3) and quaternion helpers on arrays with leading batch dimensions.

Conventions: transforms are ``(..., 4, 4)`` homogeneous matrices named ``a2b`` (maps
coordinates in frame *a* to frame *b*); quaternions are Hamilton ``(x, y, z, w)`` as in
ROS and ``scipy.spatial.transform.Rotation``; pose vectors are
``(x, y, z, qx, qy, qz, qw)``. MuJoCo and pytransform3d use ``(w, x, y, z)``: convert with
:func:`quat_wxyz_from_xyzw` and :func:`quat_xyzw_from_wxyz` at that boundary only.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from sloshlab._validation import check_quaternions, check_transforms

__all__ = [
    "compose_relative_poses",
    "invert_transforms",
    "matrices_from_rotvecs",
    "matrix_from_quat",
    "pose_vectors_from_transforms",
    "quat_about_axis",
    "quat_from_matrix",
    "quat_from_yaw_tilt",
    "quat_multiply",
    "quat_wxyz_from_xyzw",
    "quat_xyzw_from_wxyz",
    "rot_x",
    "rot_y",
    "rot_z",
    "rpy_from_matrix",
    "transform_from",
    "transforms_from_pose_vectors",
    "unwrapped_rotvecs",
]


def rot_x(angle: npt.ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about x, shape ``(..., 3, 3)``, for angles [rad]."""
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([one, zero, zero], -1),
            np.stack([zero, c, -s], -1),
            np.stack([zero, s, c], -1),
        ],
        -2,
    )


def rot_y(angle: npt.ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about y, shape ``(..., 3, 3)``, for angles [rad]."""
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([c, zero, s], -1),
            np.stack([zero, one, zero], -1),
            np.stack([-s, zero, c], -1),
        ],
        -2,
    )


def rot_z(angle: npt.ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about z, shape ``(..., 3, 3)``, for angles [rad]."""
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([c, -s, zero], -1),
            np.stack([s, c, zero], -1),
            np.stack([zero, zero, one], -1),
        ],
        -2,
    )


def transform_from(R: npt.ArrayLike, p: npt.ArrayLike) -> NDArray[np.float64]:
    """Build homogeneous transforms from rotations ``(..., 3, 3)`` and positions ``(..., 3)`` [m]."""
    R_arr = np.asarray(R, dtype=np.float64)
    p_arr = np.asarray(p, dtype=np.float64)
    shape = np.broadcast_shapes(R_arr.shape[:-2], p_arr.shape[:-1])
    T = np.zeros((*shape, 4, 4))
    T[..., :3, :3] = R_arr
    T[..., :3, 3] = p_arr
    T[..., 3, 3] = 1.0
    return T


def invert_transforms(T: npt.ArrayLike) -> NDArray[np.float64]:
    """Invert rigid transforms ``(..., 4, 4)`` without a general matrix inverse."""
    T_arr = np.asarray(T, dtype=np.float64)
    Rt = np.swapaxes(T_arr[..., :3, :3], -1, -2)
    return transform_from(Rt, -np.einsum("...ij,...j->...i", Rt, T_arr[..., :3, 3]))


def matrix_from_quat(
    quat: npt.ArrayLike, *, strict: bool = True
) -> NDArray[np.float64]:
    """Rotation matrices ``(..., 3, 3)`` from unit quaternions ``(..., 4)`` ``(x, y, z, w)``.

    Quaternions within the validation tolerance of unit norm are normalised first.
    """
    q = check_quaternions(quat, strict=strict)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty((*q.shape[:-1], 3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def quat_from_matrix(R: npt.ArrayLike) -> NDArray[np.float64]:
    """Return unit quaternions ``(..., 4)`` ``(x, y, z, w)`` with ``w >= 0`` from rotations ``(..., 3, 3)``."""
    from scipy.spatial.transform import Rotation

    R_arr = np.asarray(R, dtype=np.float64)
    flat = R_arr.reshape(-1, 3, 3)
    q = Rotation.from_matrix(flat).as_quat()
    q = np.where(q[:, 3:4] < 0, -q, q)
    return np.asarray(q.reshape(*R_arr.shape[:-2], 4), dtype=np.float64)


def quat_from_yaw_tilt(yaw: npt.ArrayLike, tilt: npt.ArrayLike) -> NDArray[np.float64]:
    """Return the quaternions (x, y, z, w), ``w >= 0``, of ``Rz(yaw) @ Rx(tilt)``.

    A yaw about the start TCP z-axis after a tilt about its x-axis (the test motions'
    two rotations, :mod:`sloshlab.trajectory.shaping`).

    Parameters
    ----------
    yaw, tilt : array-like, shape (...)
        Angles [rad], broadcast together.

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> quat_from_yaw_tilt(np.pi / 2, 0.0).round(12).tolist()
    [0.0, 0.0, 0.707106781187, 0.707106781187]
    """
    return quat_from_matrix(rot_z(yaw) @ rot_x(tilt))


def transforms_from_pose_vectors(
    pose: npt.ArrayLike, *, strict: bool = True
) -> NDArray[np.float64]:
    """Return transforms ``(..., 4, 4)`` from pose vectors ``(..., 7)`` = ``(x, y, z, qx, qy, qz, qw)``."""
    arr = np.asarray(pose, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 7:
        from sloshlab.errors import ShapeError

        msg = f"Expected pose vectors with shape (..., 7), got shape {arr.shape}"
        raise ShapeError(msg)
    return transform_from(matrix_from_quat(arr[..., 3:], strict=strict), arr[..., :3])


def pose_vectors_from_transforms(T: npt.ArrayLike) -> NDArray[np.float64]:
    """Pose vectors ``(..., 7)`` = ``(x, y, z, qx, qy, qz, qw)`` from transforms ``(..., 4, 4)``."""
    T_arr = check_transforms(T)
    return np.concatenate(
        [T_arr[..., :3, 3], quat_from_matrix(T_arr[..., :3, :3])], axis=-1
    )


def quat_wxyz_from_xyzw(quat: npt.ArrayLike) -> NDArray[np.float64]:
    """Reorder ``(x, y, z, w)`` quaternions to ``(w, x, y, z)`` (MuJoCo order)."""
    q = np.asarray(quat, dtype=np.float64)
    return np.concatenate([q[..., 3:4], q[..., :3]], axis=-1)


def quat_xyzw_from_wxyz(quat: npt.ArrayLike) -> NDArray[np.float64]:
    """Reorder ``(w, x, y, z)`` (MuJoCo order) quaternions to ``(x, y, z, w)``."""
    q = np.asarray(quat, dtype=np.float64)
    return np.concatenate([q[..., 1:], q[..., 0:1]], axis=-1)


def compose_relative_poses(
    relative: npt.ArrayLike, start: npt.ArrayLike
) -> NDArray[np.float64]:
    """Put poses given relative to a start pose into the start pose's parent frame.

    This is the convention of the lab's end-effector files: the translation is a
    displacement in the *parent* (robot base) axes and the rotation is post-multiplied
    in the *start* frame, ``p = p0 + p_rel`` and ``R = R0 @ R_rel``. (It is not the
    plain composition ``start @ relative``, whose translation would be in the start frame.)

    Parameters
    ----------
    relative : array-like, shape (..., 4, 4)
        Relative poses.
    start : array-like, shape (4, 4)
        Start pose in the parent frame.

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    rel = np.asarray(relative, dtype=np.float64)
    st = np.asarray(start, dtype=np.float64)
    return transform_from(st[:3, :3] @ rel[..., :3, :3], st[:3, 3] + rel[..., :3, 3])


def rpy_from_matrix(R: npt.ArrayLike) -> NDArray[np.float64]:
    """URDF roll-pitch-yaw [rad] of one rotation, ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

    Closed form (scipy's ``as_euler("xyz")`` gives the same angles away from gimbal lock,
    but warns there); at gimbal lock (pitch = +-pi/2) the whole remaining rotation is put
    into roll, so the result is deterministic.

    Parameters
    ----------
    R : array-like, shape (3, 3)
        Rotation matrix.

    Returns
    -------
    ndarray, shape (3,)
        ``(roll, pitch, yaw)`` [rad].

    Examples
    --------
    >>> R = rot_z(0.3) @ rot_y(-0.2) @ rot_x(1.1)
    >>> rpy_from_matrix(R).round(12).tolist()
    [1.1, -0.2, 0.3]
    """
    M = np.asarray(R, dtype=np.float64)
    cp = math.hypot(M[0, 0], M[1, 0])
    pitch = math.atan2(-M[2, 0], cp)
    if cp > 1e-12:
        roll = math.atan2(M[2, 1], M[2, 2])
        yaw = math.atan2(M[1, 0], M[0, 0])
    else:  # gimbal lock: put everything into roll
        roll = math.atan2(-M[1, 2], M[1, 1])
        yaw = 0.0
    return np.array([roll, pitch, yaw])


def quat_about_axis(axis: npt.ArrayLike, angle: npt.ArrayLike) -> NDArray[np.float64]:
    """Quaternions (x, y, z, w) of rotations by ``angle`` about one unit axis.

    Parameters
    ----------
    axis : array-like, shape (3,)
        Rotation axis (normalised here).
    angle : array-like, shape (...)
        Angles [rad]. The sign of the result follows ``w = cos(angle / 2)`` (no
        canonicalisation), so a continuous angle gives a continuous quaternion.

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> quat_about_axis([0, 0, 1], np.pi).round(12).tolist()
    [0.0, 0.0, 1.0, 0.0]
    """
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    a = np.asarray(angle, dtype=np.float64)
    out: NDArray[np.float64] = (
        Rotation.from_rotvec(a.reshape(-1, 1) * k).as_quat().reshape(*a.shape, 4)
    )
    return out


def quat_multiply(a: npt.ArrayLike, b: npt.ArrayLike) -> NDArray[np.float64]:
    """Hamilton products ``a * b`` of quaternions (x, y, z, w), shapes (..., 4) broadcast.

    ``a * b`` rotates by ``b`` first, then by ``a`` (as rotation matrices ``Ra @ Rb``).
    The product of the stored quaternions is returned without canonicalisation.
    """
    qa = np.asarray(a, dtype=np.float64)
    qb = np.asarray(b, dtype=np.float64)
    shape = np.broadcast_shapes(qa.shape, qb.shape)
    ra = Rotation.from_quat(np.broadcast_to(qa, shape).reshape(-1, 4))
    rb = Rotation.from_quat(np.broadcast_to(qb, shape).reshape(-1, 4))
    out: NDArray[np.float64] = (ra * rb).as_quat().reshape(shape)
    return out


def matrices_from_rotvecs(rotvec: npt.ArrayLike) -> NDArray[np.float64]:
    """Return rotation matrices ``(..., 3, 3)`` of rotation vectors ``(..., 3)`` [rad]."""
    rv = np.asarray(rotvec, dtype=np.float64)
    out = (
        Rotation.from_rotvec(rv.reshape(-1, 3))
        .as_matrix()
        .reshape(*rv.shape[:-1], 3, 3)
    )
    return np.asarray(out, dtype=np.float64)


def unwrapped_rotvecs(R: npt.ArrayLike) -> NDArray[np.float64]:
    """Return rotation vectors of a rotation series, continued through multiples of 2 pi.

    For rotations about one fixed axis (every lab motion family) the result is the
    axis times the continuous (unwrapped) angle, so a 720 deg turn reads 4 pi, not 0.

    Parameters
    ----------
    R : array-like, shape (n, 3, 3)
        Rotation matrices in time order.

    Returns
    -------
    ndarray, shape (n, 3)
        Rotation vectors [rad]; the axis is the first non-zero rotation's, its sign kept.
    """
    rv = Rotation.from_matrix(np.asarray(R, dtype=np.float64)).as_rotvec()
    ang = np.linalg.norm(rv, axis=1)
    axis = np.zeros_like(rv)
    nz = ang > 1e-12
    axis[nz] = rv[nz] / ang[nz, None]
    # keep the axis direction continuous and unwrap the angle along it
    ref = None
    signed = np.zeros_like(ang)
    for k in range(rv.shape[0]):
        if not nz[k]:
            continue
        if ref is None:
            ref = axis[k]
        signed[k] = ang[k] if axis[k] @ ref >= 0 else -ang[k]
    if ref is None:
        return np.zeros_like(rv, dtype=np.float64)
    unwrapped = np.unwrap(signed, period=2 * np.pi)
    return np.asarray(unwrapped[:, None] * ref[None, :], dtype=np.float64)
