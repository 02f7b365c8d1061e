"""A free tray orientation along the path (issue 13, ``orientation="free"``).

The tray's tilt is not tied to ``a - g`` (:mod:`sloshlab.design.tilt`) but is a
decision variable of the optimisation, together with the time law:

* Two angles ``alpha(s), beta(s)`` [rad], rotations about the nominal tray frame's own
  ``x`` and ``y`` axes (the heading-following frame: on an upright tray both are
  horizontal and turn with the yaw), as the rotation vector ``(alpha, beta, 0)``
  right-multiplied onto the nominal orientation, about a declared pivot (a point of
  the tray frame that keeps its nominal path).
* Each angle is a clamped cubic B-spline of the path progress ``s`` with uniform
  knots and ``n + 2`` coefficients, the first and last zero: the tray is at its
  nominal orientation at both ends, and in between the ``n`` interior coefficients
  per axis are free.

Because the tilt is a smooth function of ``s``, it works with any time law: its
angular velocity is ``psi'(s) s_dot`` and its angular acceleration
``psi''(s) s_dot^2 + psi'(s) s_ddot``, both bounded for a knot law (piecewise
constant ``s_ddot``). At rest (``s_dot = 0``) the tray does not turn. The joints
come from the closed-form IK per sample (:func:`sloshlab.design.tilt.tilted_joints`:
the branch nearest the untilted joints, continuity checked), and the joint limits
and the models see the oriented motion.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.frames import matrices_from_rotvecs

__all__ = [
    "PIVOTS",
    "orientation_angles",
    "orientation_fit",
    "oriented_poses",
]

#: Declared pivots of the free orientation (see ``DesignOptions.orientation_pivot``).
PIVOTS = ("pendulum", "tcp", "flange", "wrist")

#: Degree of the angle splines.
DEGREE = 3


def _knots(n_coef: int) -> NDArray[np.float64]:
    deg = min(DEGREE, n_coef - 1)
    return np.concatenate(
        [np.zeros(deg), np.linspace(0.0, 1.0, n_coef - deg + 1), np.ones(deg)]
    )


def _coefficients(coeffs: npt.ArrayLike) -> NDArray[np.float64]:
    """Interior coefficients ``(2 * n,)`` -> full ``(2, n + 2)`` with zero ends."""
    c = np.asarray(coeffs, dtype=np.float64)
    if c.ndim != 1 or c.size < 2 or c.size % 2 or not bool(np.isfinite(c).all()):
        msg = (
            "orientation coefficients must be 2 * n finite values (n >= 1 per axis), "
            f"got shape {c.shape}"
        )
        raise ConfigError(msg)
    inner = c.reshape(2, -1)
    z = np.zeros((2, 1))
    return np.concatenate([z, inner, z], axis=1)


def orientation_angles(coeffs: npt.ArrayLike, s: npt.ArrayLike) -> NDArray[np.float64]:
    """Tilt angles about the tray's ``x`` and ``y`` axes at the progress ``s`` [rad].

    Parameters
    ----------
    coeffs : array-like, shape (2 * n,)
        Interior B-spline coefficients, ``alpha`` first then ``beta`` [rad].
    s : array-like, shape (...)
        Path progress in [0, 1] (clipped).

    Returns
    -------
    ndarray, shape (..., 2)
        ``(alpha, beta)``; exactly zero at ``s = 0`` and ``s = 1``.
    """
    from scipy.interpolate import BSpline

    full = _coefficients(coeffs)
    knots = _knots(full.shape[1])
    deg = min(DEGREE, full.shape[1] - 1)
    x = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    out = np.stack([BSpline(knots, full[k], deg)(x) for k in range(2)], axis=-1)
    # exactly upright at the ends (the rest before and after the motion)
    out[(x <= 0.0) | (x >= 1.0)] = 0.0
    return np.asarray(out, dtype=np.float64)


def oriented_poses(
    tcp2world: npt.ArrayLike,
    angles: npt.ArrayLike,
    pivot: npt.ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Tray poses turned by the body-frame tilt ``(alpha, beta)`` about ``pivot``.

    Parameters
    ----------
    tcp2world : array-like, shape (..., 4, 4)
        Nominal tray poses.
    angles : array-like, shape (..., 2)
        Tilt about the nominal tray's ``x`` and ``y`` axes [rad] (the rotation
        vector ``(alpha, beta, 0)`` in the tray frame).
    pivot : array-like, shape (3,)
        Rotation centre in the tray frame [m]; it keeps its nominal path.

    Returns
    -------
    poses : ndarray, shape (..., 4, 4)
    tilt : ndarray, shape (...)
        Angle between the turned and the nominal tray axis (tray ``z``) [rad].
    """
    T = np.asarray(tcp2world, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    c = np.asarray(pivot, dtype=np.float64)
    rv = np.concatenate([a, np.zeros((*a.shape[:-1], 1))], axis=-1)
    Rb = matrices_from_rotvecs(rv)
    R0 = T[..., :3, :3]
    R = R0 @ Rb
    out = T.copy()
    out[..., :3, :3] = R
    # the pivot keeps its place: p + R0 c = p' + R c
    out[..., :3, 3] = T[..., :3, 3] + R0 @ c - R @ c
    tilt = np.arccos(np.clip(Rb[..., 2, 2], -1.0, 1.0))
    return out, np.asarray(tilt, dtype=np.float64)


def orientation_fit(
    s: npt.ArrayLike,
    nominal: npt.ArrayLike,
    tilted: npt.ArrayLike,
    n: int,
) -> NDArray[np.float64]:
    """Least-squares coefficients of the free orientation closest to a given tilt.

    A warm start: the tilt of another motion (e.g. the acceleration compensation of
    :func:`sloshlab.design.tilt.tilted_poses`) projected on the angle splines.

    Parameters
    ----------
    s : array-like, shape (m,)
        Path progress of the samples.
    nominal, tilted : array-like, shape (m, 4, 4)
        Nominal and tilted tray poses of the same samples; the tilt is taken as
        twist-free (about a horizontal axis of the nominal tray frame, as the
        compensation's is).
    n : int
        Interior coefficients per axis.

    Returns
    -------
    ndarray, shape (2 * n,)
        ``alpha`` then ``beta`` interior coefficients [rad].
    """
    from scipy.interpolate import BSpline

    x = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    R0 = np.asarray(nominal, dtype=np.float64)[..., :3, :3]
    R = np.asarray(tilted, dtype=np.float64)[..., :3, :3]
    Rb = np.swapaxes(R0, -1, -2) @ R
    # a twist-free tilt by theta about the body axis (ux, uy, 0) turns z into
    # (uy sin theta, -ux sin theta, cos theta): the rotation vector is theta u
    theta = np.arccos(np.clip(Rb[:, 2, 2], -1.0, 1.0))
    f = np.where(theta > 1e-9, theta / np.maximum(np.sin(theta), 1e-300), 1.0)
    ab = np.stack([-Rb[:, 1, 2] * f, Rb[:, 0, 2] * f], axis=-1)
    knots = _knots(n + 2)
    deg = min(DEGREE, n + 1)
    B = BSpline.design_matrix(x, knots, deg).toarray()[:, 1:-1]
    coef, *_ = np.linalg.lstsq(B, ab, rcond=None)
    return np.asarray(coef.T.reshape(-1), dtype=np.float64)
