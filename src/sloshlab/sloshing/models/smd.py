"""Spring-mass-damper (SMD) sloshing models: Schoenflies (yaw) and tilting forms.

One sloshing mass m_1 with coordinates ``q = (x, y)`` relative to the container axis.
Linear models (``L``): a planar spring, ``A = I``. Nonlinear models (``NL``): the mass
rides on the paraboloid ``z = r^2/(2 l)`` (``1/(2l) = omega^2/(2g)``) plus a spring
``V = alpha k R^2 (r/R)^(2w)/(2w)``; Rayleigh damping on the velocity relative to the
container including ``z_dot`` (reference ``sloshing_models.md`` §3).

Inputs ``u`` (all models): ``u = (ax, ay, az, th, thd, thdd, psi, psid, psidd, cos th,
sin th, cos psi, sin psi)``: acceleration of the container bottom centre O in the model
frame [m/s^2], container yaw and derivatives, tilt about the model y axis and
derivatives, and the cosines/sines of yaw and tilt.

Parameters ``p`` (see :data:`P_LAYOUT`): ``omega, zeta, g, l, alpha_eff, w, H, k/J,
yaw_mode, nonlinear``.

Schoenflies form, :func:`rhs_smd_schoen` (thesis L1, L2, NL1, NL2 and Lk, NLk)
-----------------------------------------------------------------------------------
``A(q) q'' = D q' + K q + R_th a0 + n q`` with ``beta = omega^4/g^2``::

    A  = I + beta q q^T (NL)                 D = [[-2 zeta w, 2 thl'], [-2 thl', -2 zeta w]]
    K  = [[thl'^2 - w^2 (1 + az/g), thl''], [-thl'', thl'^2 - w^2 (1 + az/g)]]
    R_th = [[-cos thl, -sin thl], [sin thl, -cos thl]],   a0 = (ax, ay)
    n  = -beta |q'|^2 - 2 zeta w beta q.q' - w^2 alpha_eff |q|^(2w-2)   (NL; 0 for L)

``q`` is expressed in a frame yawing with the liquid angle ``thl``:

==========  =====  ===========================================================
yaw_mode    value  liquid yaw
==========  =====  ===========================================================
none        0      ``thl = 0`` (L1, L2, NL1, NL2: translation only)
lag         1      states ``thl, thl'`` with ``J thl'' = k (th' - thl')`` (Lk, NLk)
follow      2      ``thl = th`` (liquid yaw = container yaw)
==========  =====  ===========================================================

State table:

=====  ========  ======
index  name      unit
=====  ========  ======
0      x         m
1      y         m
2      x_dot     m/s
3      y_dot     m/s
4      thl       rad
5      thl_dot   rad/s
=====  ========  ======

Tilting form, :func:`rhs_smd_tilt` (Ltilt, NLtilt)
--------------------------------------------------
The container tilts by ``psi`` about the model y axis through O; the mass is at height
``H`` (``H + r^2/(2l)`` for NL) above O along the container axis, ``q`` in the
container frame. With ``g_ax = (g + az) cos psi + ax sin psi - psi'^2 H``::

    x'' = -2 zeta w x' + [-(w^2/g) g_ax + psi'^2] x - H psi'' - (ax cos psi - az sin psi)
          + g sin psi
    y'' = -2 zeta w y' - (w^2/g) g_ax y - ay

NL: ``A`` on the left, ``+ (n + psi'' (w^2/g) x) q`` and the gyroscopic terms with the
*corrected* form ``-2 psi' (w^2/g) y y'`` (x equation) and ``+2 psi' (w^2/g) y x'``
(y equation); the lab code swaps the velocities (reference §3.6). States: ``x, y,
x_dot, y_dot``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from sloshlab.sloshing.models._yaw import liquid_yaw

__all__ = ["P_LAYOUT", "rhs_smd_schoen", "rhs_smd_tilt"]

#: Names of the parameter vector entries shared by the single-mode models.
P_LAYOUT = (
    "omega",
    "zeta",
    "g",
    "l",
    "alpha_eff",
    "w",
    "H",
    "k_over_J",
    "yaw_mode",
    "nonlinear",
)


@njit(cache=True, error_model="numpy", inline="always")
def rhs_smd_schoen(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the Schoenflies SMD (writes ``out``, shape (6,))."""
    w = p[0]
    z = p[1]
    g = p[2]
    alpha = p[4]
    wexp = p[5]
    nl = p[9] > 0.5
    qx = x[0]
    qy = x[1]
    vx = x[2]
    vy = x[3]
    c, s, thdl, thddl = liquid_yaw(x, u, p, out)
    w2 = w * w
    kd = thdl * thdl - w2 * (1.0 + u[2] / g)
    bx = (
        -2.0 * z * w * vx + 2.0 * thdl * vy + kd * qx + thddl * qy - c * u[0] - s * u[1]
    )
    by = (
        -2.0 * thdl * vx - 2.0 * z * w * vy - thddl * qx + kd * qy + s * u[0] - c * u[1]
    )
    if nl:
        beta = w2 * w2 / (g * g)
        r2 = qx * qx + qy * qy
        n = -beta * (vx * vx + vy * vy) - 2.0 * z * w * beta * (qx * vx + qy * vy)
        if alpha != 0.0:
            n -= w2 * alpha * (r2 if wexp == 2.0 else r2 ** (wexp - 1.0))
        bx += n * qx
        by += n * qy
        qb = qx * bx + qy * by
        f = beta * qb / (1.0 + beta * r2)
        bx -= f * qx
        by -= f * qy
    out[0] = vx
    out[1] = vy
    out[2] = bx
    out[3] = by


@njit(cache=True, error_model="numpy", inline="always")
def rhs_smd_tilt(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the tilting SMD (writes ``out``, shape (4,))."""
    w = p[0]
    z = p[1]
    g = p[2]
    alpha = p[4]
    wexp = p[5]
    nl = p[9] > 0.5
    qx = x[0]
    qy = x[1]
    vx = x[2]
    vy = x[3]
    ax = u[0]
    ay = u[1]
    az = u[2]
    psd = u[7]
    psdd = u[8]
    w2 = w * w
    wg = w2 / g
    r2 = qx * qx + qy * qy
    H = p[6]
    if nl:
        H += 0.5 * wg * r2
    cp = u[11]
    sp = u[12]
    gax = (g + az) * cp + ax * sp - psd * psd * H
    kap = -wg * gax
    bx = (
        -2.0 * z * w * vx
        + (kap + psd * psd) * qx
        - H * psdd
        - (ax * cp - az * sp)
        + g * sp
    )
    by = -2.0 * z * w * vy + kap * qy - ay
    if nl:
        beta = wg * wg
        n = -beta * (vx * vx + vy * vy) - 2.0 * z * w * beta * (qx * vx + qy * vy)
        if alpha != 0.0:
            n -= w2 * alpha * (r2 if wexp == 2.0 else r2 ** (wexp - 1.0))
        n += psdd * wg * qx
        bx += n * qx - 2.0 * psd * wg * qy * vy
        by += n * qy + 2.0 * psd * wg * qy * vx
        qb = qx * bx + qy * by
        f = beta * qb / (1.0 + beta * r2)
        bx -= f * qx
        by -= f * qy
    out[0] = vx
    out[1] = vy
    out[2] = bx
    out[3] = by
