"""Model states to the sloshing height at the wall and its direction.

The height formulas of every model family (the ``height=`` option of
:func:`sloshlab.sloshing.predict`; the module docstring there lists them), applied to a
state history of any leading shape.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.sloshing._specs import _Spec
from sloshlab.sloshing.container import Container


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi, dtype=np.float64)


def _outputs(
    spec: _Spec,
    c: Container,
    p: NDArray[np.float64],
    X: NDArray[np.float64],
    U: NDArray[np.float64],
    motion_azimuth: float | NDArray[np.float64],
    height: str,
) -> tuple[NDArray[np.float64], NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    R = c.radius
    m = c.mode(1)
    extra: dict[str, NDArray[np.float64]] = {}
    if spec.rhs in ("smd_schoen", "smd_tilt"):
        gam = {"gamma_l": m.gamma_l, "gamma_nl": m.gamma_nl}.get(height)
        if gam is None:
            msg = f"height {height!r} is not defined for model family SMD; use gamma_l or gamma_nl"
            raise ConfigError(msg)
        eta = gam * np.hypot(X[..., 0], X[..., 1])
        az = np.arctan2(X[..., 1], X[..., 0])
        if spec.rhs == "smd_schoen":
            thl = (
                X[..., 4]
                if spec.yaw_mode == 1
                else (U[..., 3] if spec.yaw_mode == 2 else 0.0)
            )
            az = az + thl
    elif spec.rhs in ("pend_yx_schoen", "pend_yx_tilt", "pend_6d"):
        cy, sy = np.cos(X[..., 0]), np.sin(X[..., 0])
        cx, sx = np.cos(X[..., 1]), np.sin(X[..., 1])
        if height == "tan":
            eta = R * np.sqrt(np.maximum(1.0 / (cy * cx) ** 2 - 1.0, 0.0))
        elif height == "rad":
            eta = m.k_pend * np.sqrt((sy * cx) ** 2 + sx**2)
        elif height == "vert":
            eta = m.k_pend * np.sqrt(np.maximum(2.0 * (1.0 - cx * cy), 0.0))
        else:
            msg = f"height {height!r} is not defined for pendulum models; use tan, rad or vert"
            raise ConfigError(msg)
        az = np.arctan2(sx, sy * cx)
        if spec.rhs == "pend_yx_schoen":
            thl = (
                X[..., 4]
                if spec.yaw_mode == 1
                else (U[..., 3] if spec.yaw_mode == 2 else 0.0)
            )
            az = az + thl
    elif spec.rhs == "pend_planar":
        eta = R * np.abs(np.tan(X[..., 0]))
        az = np.where(X[..., 0] >= 0.0, 0.0, np.pi)
    elif spec.rhs == "pend_zy":
        eta = R * np.abs(np.tan(X[..., 0]))
        az = X[..., 1] + np.where(X[..., 0] >= 0.0, 0.0, np.pi)
    elif spec.rhs == "nmm":
        from sloshlab.sloshing.models.nonlinear_modal import wall_elevation

        crest, az = wall_elevation(X)
        eta = np.maximum(crest, 0.0)
        extra["eta_mode1"] = np.hypot(X[..., 0], X[..., 1])
    else:
        n = int(p[0])
        gams = p[5::4][:n]
        ax_ = X[..., 0 : 2 * n : 2] @ gams
        ay_ = X[..., 1 : 2 * n : 2] @ gams
        eta = np.hypot(ax_, ay_)
        az = np.arctan2(ay_, ax_)
        extra["eta_mode1"] = gams[0] * np.hypot(X[..., 0], X[..., 1])
    if spec.parabola:
        par = R**2 * U[..., 4] ** 2 / (4.0 * c.g)
        extra["eta_translation"] = eta.copy()
        eta = eta + par
        extra["eta_parabola"] = np.broadcast_to(par, eta.shape)
    direction = _wrap(np.asarray(az, dtype=np.float64) + motion_azimuth)
    direction = np.where(eta > 1e-12, direction, np.nan)
    return np.asarray(eta, dtype=np.float64), direction, extra
