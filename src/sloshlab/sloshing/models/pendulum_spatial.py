"""Spherical pendulum with a moving pivot and a general container orientation (P6D).

A point mass at distance ``l = g/omega^2`` from a pivot fixed in the container at
``d`` along its axis above the reference point O (``d = d_n``, the pendulum hinge of
reference ``sloshing_models.md`` §4.2: ``h - L_n`` above the container bottom), on a
rigid massless rod, with Rayleigh damping on the velocity relative to the container
(``-2 zeta omega`` in each angle equation, as the other pendulums). The container moves
with the general rigid-body motion of :mod:`sloshlab.sloshing.motion`: O accelerates
with ``a_O``, and the container axis turns in any direction.

Frame and liquid yaw. The equations are written in the twist-free container frame
``Q = [e1, e2, a]`` (angular velocity ``W = (W1, W2, 0)``, no component along the
container axis): the pendulum is not dragged round by the container's spin about its
own axis. That is the liquid-yaw convention ``none`` of PYX, L2, NL2 and multimode; the
``follow`` (P2) and viscous ``lag`` (P1) conventions are not offered here.

Bob (YX parametrisation in the frame, as ``odeTiltP``):
``r = O + Q (d e3 + l u)``, ``u = R_y(-phy) R_x(phx) (0, 0, -1) =
(sin phy cos phx, sin phx, -cos phy cos phx)``. With ``rho = l u`` and the general
rigid-body kinematics of a point fixed in a moving frame, Newton's law for the bob in
the frame is::

    rho'' = -s_P - W' x rho - W x (W x rho) - 2 W x rho' - 2 zeta w rho' + T u
    s_P   = s + W' x (d e3) + W x (W x d e3) = (s1 + d W2', s2 - d W1', s3 - d |W|^2)

(``s = Q^T (a_O + g z)``, the specific force of O; ``T`` the rod tension per unit
mass). Projected on the tangent vectors ``u_phy = (cos phy cos phx, 0, sin phy cos phx)``
(norm ``cos phx``) and ``u_phx = (-sin phy sin phx, cos phx, cos phy sin phx)`` (norm 1),
which are perpendicular to ``u`` and to each other, the tension drops out::

    phy'' = (u_phy . F) / (l cos^2 phx) + 2 tan phx phy' phx'
    phx'' = (u_phx . F) / l - sin phx cos phx phy'^2

with ``F`` the right-hand side above without ``T u`` (the velocity terms come from the
second derivatives of ``u``: ``u_phy . u_phy,phx = -cos phx sin phx`` and ``u_phx .
u_phy,phy = sin phx cos phx``, the others vanish).

Reductions: a tilt about a fixed horizontal axis (``W = (0, psi')``) is ``odeTiltP``
(:func:`~.pendulum.rhs_pend_yx_tilt`, Ptilt); an upright container (``W = 0``) is
``odeSchoenP`` with ``thl = 0`` (PYX). The sloshing heights are those of the other
pendulums (PEN-tan ``R tan beta`` with ``cos beta = cos phy cos phx``, PEN-rad,
PEN-vert), measured along the container axis from the rest plane perpendicular to it;
a static tilt ``psi`` gives ``R tan psi`` (the level surface), as multimode.

Inputs ``u``: columns 13-22 of
:meth:`~sloshlab.sloshing.motion.ContainerMotion.model_inputs`. Parameters ``p`` as in
:mod:`.smd` (``p[0]`` omega, ``p[1]`` zeta, ``p[2]`` g, ``p[3]`` l, ``p[6]`` d).
States: ``phy, phx, phy_dot, phx_dot`` [rad, rad/s].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["rhs_pend_6d"]


@njit(cache=True, error_model="numpy", fastmath={"afn", "contract"}, inline="always")
def rhs_pend_6d(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the general-orientation spherical pendulum (shape (4,))."""
    w = p[0]
    z = p[1]
    g = p[2]
    l = p[3]
    d = p[6]
    phy = x[0]
    phx = x[1]
    vy = x[2]
    vx = x[3]
    w1 = u[19]
    w2 = u[20]
    wd1 = u[21]
    wd2 = u[22]
    # specific force of the pivot in the frame
    sp1 = u[13] + g * u[16] + d * wd2
    sp2 = u[14] + g * u[17] - d * wd1
    sp3 = u[15] + g * u[18] - d * (w1 * w1 + w2 * w2)
    cy = math.cos(phy)
    sy = math.sin(phy)
    cx = math.cos(phx)
    sx = math.sin(phx)
    # rod direction and tangent vectors
    r1 = l * sy * cx
    r2 = l * sx
    r3 = -l * cy * cx
    ty1 = cy * cx
    ty3 = sy * cx
    tx1 = -sy * sx
    tx2 = cx
    tx3 = cy * sx
    # relative velocity rho'
    v1 = l * (ty1 * vy + tx1 * vx)
    v2 = l * tx2 * vx
    v3 = l * (ty3 * vy + tx3 * vx)
    # W' x rho (W' = (wd1, wd2, 0))
    e1 = wd2 * r3
    e2 = -wd1 * r3
    e3 = wd1 * r2 - wd2 * r1
    # W x (W x rho) = W (W . rho) - rho |W|^2
    wr = w1 * r1 + w2 * r2
    ww = w1 * w1 + w2 * w2
    c1 = w1 * wr - r1 * ww
    c2 = w2 * wr - r2 * ww
    c3 = -r3 * ww
    # 2 W x rho'
    k1 = 2.0 * (w2 * v3)
    k2 = -2.0 * (w1 * v3)
    k3 = 2.0 * (w1 * v2 - w2 * v1)
    dmp = 2.0 * z * w
    f1 = -sp1 - e1 - c1 - k1 - dmp * v1
    f2 = -sp2 - e2 - c2 - k2 - dmp * v2
    f3 = -sp3 - e3 - c3 - k3 - dmp * v3
    out[0] = vy
    out[1] = vx
    out[2] = (ty1 * f1 + ty3 * f3) / (l * cx * cx) + 2.0 * sx / cx * vy * vx
    out[3] = (tx1 * f1 + tx2 * f2 + tx3 * f3) / l - sx * cx * vy * vy
