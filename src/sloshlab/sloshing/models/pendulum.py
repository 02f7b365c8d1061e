"""Pendulum sloshing models (thesis §2.1.1, reference ``sloshing_models.md`` §4).

A point mass at distance ``l = g/omega^2`` from a pivot fixed to the container, with
Rayleigh damping on the velocity relative to the container (``-2 zeta omega`` in each
angle equation). Inputs ``u`` and parameters ``p`` as in :mod:`.smd` (``p[6]`` is the
pivot distance ``d`` from the tilt centre O along the container axis, ``p[10]`` the
offset ``d_x`` of eq. 2.6).

Spherical, second parametrisation (YX) with container yaw, :func:`rhs_pend_yx_schoen`
(P1, P2, PYX). Bob ``r = O + R_z(thl) R_y(-phy) R_x(phx) (0, 0, -l)``::

    cos phx phy'' = -2 zeta w cos phx phy' - (w^2 + az/l) sin phy
                    - (1/l) cos phy (c ax + s ay) + 2 sin phx phy' phx'
                    + cos phy sin phx thl'' + cos phy cos phx (sin phy thl'^2 + 2 thl' phx')
    phx'' = -2 zeta w phx' + (1/l)(c sin phx sin phy + s cos phx) ax
            + (1/l)(s sin phx sin phy - c cos phx) ay - sin phx cos phy (w^2 + az/l)
            - cos phx sin phx phy'^2 - sin phy thl'' + cos phx cos^2 phy sin phx thl'^2
            - 2 cos^2 phx cos phy thl' phy'

(``c, s = cos thl, sin thl``; liquid yaw ``thl`` as in the SMD: none / lag / follow.)
The linear form is the SMD matrix form with the inputs divided by ``l``.
States: ``phy, phx, phy_dot, phx_dot, thl, thl_dot`` [rad, rad/s].

Spherical tilting (YX), :func:`rhs_pend_yx_tilt` (Ptilt). Bob
``r = O + R_y(psi) ((0, 0, d) + R_y(-phy) R_x(phx) (0, 0, -l))``::

    cos phx phy'' = -2 zeta w cos phx phy' - (1/l) cos(psi - phy) ax
                    + (1/l) sin(psi - phy)(az + g) + (1/l)(l cos phx - d cos phy) psi''
                    - 2 sin phx phx' (psi' - phy') + (d/l) sin phy psi'^2
    phx'' = -2 zeta w phx' - (1/l) sin phx sin(psi - phy) ax
            - (1/l) sin phx cos(psi - phy)(az + g) - (1/l) cos phx ay
            - (1/l) sin phx (l cos phx - d cos phy) psi'^2 + (d/l) sin phx sin phy psi''
            - sin phx cos phx phy'^2 + 2 sin phx cos phx psi' phy'

States: ``phy, phx, phy_dot, phx_dot``.

Planar, decentred along z and x (thesis eq. 2.6, damping added), :func:`rhs_pend_planar`
(PL, PNL, Ptilt_planar), with ``beta = -psi`` (the thesis tilts the other way)::

    th'' = -2 zeta w th' - (1 - (d/l) cos th + (dx/l) sin th) beta''
           - (1/l) sin(beta + th)(az + g) - (1/l) cos(beta + th) ax
           + ((d/l) sin th + (dx/l) cos th) beta'^2

``d = dx = 0`` is the centred tilting (eq. 2.4), ``dx = 0`` eq. 2.5, ``psi = 0`` the
planar pendulum (eq. 2.1-2.3 with the forcing the thesis omits). States: ``th, th_dot``.

Spherical, first parametrisation (ZY), :func:`rhs_pend_zy` (PZY), thesis eq. 2.7-2.8
with the corrected ``cos th sin th ph'^2`` term::

    th'' = -2 zeta w th' - (1/l) cos th (cos ph ax + sin ph ay) - (w^2 + az/l) sin th
           + cos th sin th ph'^2
    sin th ph'' = -2 zeta w sin th ph' + (1/l)(sin ph ax - cos ph ay) - 2 cos th th' ph'

Singular at ``th = 0`` (thesis §2.1.1): ``sin th`` is floored at 1e-6. States: ``th, ph,
th_dot, ph_dot``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sloshlab.sloshing.models._yaw import liquid_yaw

__all__ = ["rhs_pend_planar", "rhs_pend_yx_schoen", "rhs_pend_yx_tilt", "rhs_pend_zy"]


@njit(cache=True, error_model="numpy", fastmath={"afn", "contract"}, inline="always")
def rhs_pend_yx_schoen(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the YX spherical pendulum with yaw (``out`` shape (6,))."""
    w = p[0]
    z = p[1]
    l = p[3]
    nl = p[9] > 0.5
    phy = x[0]
    phx = x[1]
    vy = x[2]
    vx = x[3]
    c, s, thdl, thddl = liquid_yaw(x, u, p, out)
    ax = u[0]
    ay = u[1]
    geff = w * w + u[2] / l
    out[0] = vy
    out[1] = vx
    if nl:
        cy = math.cos(phy)
        sy = math.sin(phy)
        cx = math.cos(phx)
        sx = math.sin(phx)
        a = (
            -2.0 * z * w * cx * vy
            - geff * sy
            - cy * (c * ax + s * ay) / l
            + 2.0 * sx * vy * vx
            + cy * sx * thddl
            + cy * cx * (sy * thdl * thdl + 2.0 * thdl * vx)
        )
        out[2] = a / cx
        out[3] = (
            -2.0 * z * w * vx
            + (c * sx * sy + s * cx) * ax / l
            + (s * sx * sy - c * cx) * ay / l
            - sx * cy * geff
            - cx * sx * vy * vy
            - sy * thddl
            + cx * cy * cy * sx * thdl * thdl
            - 2.0 * cx * cx * cy * thdl * vy
        )
    else:
        kd = thdl * thdl - geff
        out[2] = (
            -2.0 * z * w * vy
            + 2.0 * thdl * vx
            + kd * phy
            + thddl * phx
            + (-c * ax - s * ay) / l
        )
        out[3] = (
            -2.0 * thdl * vy
            - 2.0 * z * w * vx
            - thddl * phy
            + kd * phx
            + (s * ax - c * ay) / l
        )


@njit(cache=True, error_model="numpy", fastmath={"afn", "contract"}, inline="always")
def rhs_pend_yx_tilt(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the YX spherical tilting pendulum (``out`` shape (4,))."""
    w = p[0]
    z = p[1]
    g = p[2]
    l = p[3]
    d = p[6]
    nl = p[9] > 0.5
    phy = x[0]
    phx = x[1]
    vy = x[2]
    vx = x[3]
    ax = u[0]
    ay = u[1]
    gz = u[2] + g
    psd = u[7]
    psdd = u[8]
    cp = u[11]
    sp = u[12]
    out[0] = vy
    out[1] = vx
    if nl:
        cy = math.cos(phy)
        sy = math.sin(phy)
        cx = math.cos(phx)
        sx = math.sin(phx)
        cr = cp * cy + sp * sy  # cos(psi - phy)
        sr = sp * cy - cp * sy  # sin(psi - phy)
        a = (
            -2.0 * z * w * cx * vy
            - cr * ax / l
            + sr * gz / l
            + (l * cx - d * cy) * psdd / l
            - 2.0 * sx * vx * (psd - vy)
            + d / l * sy * psd * psd
        )
        out[2] = a / cx
        out[3] = (
            -2.0 * z * w * vx
            - sx * sr * ax / l
            - sx * cr * gz / l
            - cx * ay / l
            - sx * (l * cx - d * cy) * psd * psd / l
            + d / l * sx * sy * psdd
            - sx * cx * vy * vy
            + 2.0 * sx * cx * psd * vy
        )
    else:
        gax = sp * ax + cp * gz
        out[2] = (
            -2.0 * z * w * vy
            - cp * ax / l
            + sp * gz / l
            - gax * phy / l
            + (l - d) * psdd / l
            + d / l * phy * psd * psd
        )
        out[3] = (
            -2.0 * z * w * vx - gax * phx / l - ay / l - (l - d) * phx * psd * psd / l
        )


@njit(cache=True, error_model="numpy", fastmath={"afn", "contract"}, inline="always")
def rhs_pend_planar(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the planar (tilting) pendulum, eq. 2.6 (``out`` shape (2,))."""
    w = p[0]
    z = p[1]
    g = p[2]
    l = p[3]
    d = p[6]
    dx = p[10]
    nl = p[9] > 0.5
    th = x[0]
    v = x[1]
    ax = u[0]
    gz = u[2] + g
    cb = u[11]
    sb = -u[12]
    bd = -u[7]
    bdd = -u[8]
    out[0] = v
    if nl:
        ct = math.cos(th)
        st = math.sin(th)
        sbt = sb * ct + cb * st  # sin(beta + th)
        cbt = cb * ct - sb * st  # cos(beta + th)
        out[1] = (
            -2.0 * z * w * v
            - (1.0 - d / l * ct + dx / l * st) * bdd
            - sbt * gz / l
            - cbt * ax / l
            + (d / l * st + dx / l * ct) * bd * bd
        )
    else:
        out[1] = (
            -2.0 * z * w * v
            - (1.0 - d / l + dx / l * th) * bdd
            - (sb + th * cb) * gz / l
            - (cb - th * sb) * ax / l
            + (d / l * th + dx / l) * bd * bd
        )


@njit(cache=True, error_model="numpy", fastmath={"afn", "contract"}, inline="always")
def rhs_pend_zy(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the ZY spherical pendulum, eq. 2.7-2.8 (``out`` shape (4,))."""
    w = p[0]
    z = p[1]
    l = p[3]
    th = x[0]
    ph = x[1]
    vt = x[2]
    vp = x[3]
    ax = u[0]
    ay = u[1]
    geff = w * w + u[2] / l
    ct = math.cos(th)
    st = math.sin(th)
    if abs(st) < 1e-6:
        st = 1e-6 if st >= 0.0 else -1e-6
    cph = math.cos(ph)
    sph = math.sin(ph)
    out[0] = vt
    out[1] = vp
    out[2] = (
        -2.0 * z * w * vt
        - ct * (cph * ax + sph * ay) / l
        - geff * math.sin(th)
        + ct * math.sin(th) * vp * vp
    )
    out[3] = (
        -2.0 * z * w * st * vp + (sph * ax - cph * ay) / l - 2.0 * ct * vt * vp
    ) / st
