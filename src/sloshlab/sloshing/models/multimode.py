"""Multi-mode linear potential-flow reference (reference ``sloshing_models.md`` §5).

Inviscid, irrotational, small-amplitude flow in a cylinder; the free surface is
``eta(r, th, t) = sum_n (a_n^1 cos th + a_n^2 sin th) J1(xi_n r/R)/J1(xi_n)`` with the
wall elevations ``a_n = gamma_n q_n``, ``gamma_n = (omega_n^2/g) 2R/(xi_n^2 - 1)``,
measured along the container axis from the rest plane perpendicular to it, in the
twist-free container frame ``[e1, e2, a]`` of :mod:`sloshlab.sloshing.motion` (the
liquid does not follow the container's spin about its own axis). Each mode is one
linear oscillator driven by the container's general orientation::

    q_n1'' = -2 zeta_n w_n q_n1' - (w_n^2/g) g_ax q_n1 + W2^2 q_n1 - W1 W2 q_n2
             - H_n W2' - s1
    q_n2'' = -2 zeta_n w_n q_n2' - (w_n^2/g) g_ax q_n2 + W1^2 q_n2 - W1 W2 q_n1
             + H_n W1' - s2
    g_ax = s3 - (W1^2 + W2^2) H_n

with ``s = Q^T (a_O + g z)`` the specific force of the container reference point O in
the frame (``s = (0, 0, g)`` at rest), ``W = (W1, W2, 0)`` the frame's angular velocity
and ``W'`` its angular acceleration (frame components; inputs 13-22 of
:meth:`~sloshlab.sloshing.motion.ContainerMotion.model_inputs`).

Derivation. Linear potential flow in a container moving with the rigid-body motion
``(a_O, W, W')``: the wall condition ``d phi/dn = (v_O + W x r) . n`` splits the absolute
potential into the translation part and the Stokes-Zhukovsky pitch potentials; the
free-surface conditions, expanded in the Dini series of ``x = r cos th`` (coefficients
``c_n = 2R/(xi_n^2 - 1)``), give one oscillator per mode and direction, forced by the
in-plane specific force ``s1, s2`` (coefficient ``-(w_n^2/g) c_n``, §5) and by the
pitch acceleration about the in-plane axis perpendicular to the mode's direction with
the lever ``H_n = h - z_O - (2R/xi_n) tanh(xi_n h/(2R))`` (``docs/notes/issue-4.md``).
The lever enters as the acceleration of the point ``H_n a`` of the frame,
``W' x (H_n a) = H_n (W2', -W1', 0)``, so mode direction 1 gets ``-H_n W2'`` and
direction 2 gets ``+H_n W1'``. The terms beyond linear order are the rigid-body
kinematics of that equivalent mass point ``r = (q_n1, q_n2, H_n)`` constrained to its
plane, exactly as in the one-axis form (and the tilting SMD of §3.6): the in-plane part
of ``-W x (W x r)`` is ``(W2^2 q_1 - W1 W2 q_2, W1^2 q_2 - W1 W2 q_1)``, its axial part
``+|W|^2 H_n`` lowers the effective gravity ``g_ax`` that sets the stiffness; Coriolis
and ``W' x q`` are axial (taken by the constraint). The container's axis is an axis of
symmetry, so the form is covariant under a turn of ``e1, e2`` about it.

Reductions. A tilt ``psi`` about the fixed axis ``y_m`` gives ``W = (0, psi')``,
``s = (ax cos psi - (az + g) sin psi, ay, ax sin psi + (az + g) cos psi)``, i.e. exactly
the one-axis form used before (``q'' = ... + [-(w^2/g) g_ax + psi'^2] q_x - H psi'' -
(ax cos psi - az sin psi) + g sin psi``). Upright (``W = 0``, ``s = (ax, ay, g + az)``) it
is ``a_n'' + 2 zeta w a_n' + w_n^2 (1 + az/g) a_n = -(w_n^2/g) 2R/(xi_n^2 - 1) a_x`` of §5
(damping added ad hoc). A static tilt gives ``sum_n gamma_n q_n = R tan psi``: the level
surface, seen from the container. The wall maximum is ``sqrt((sum a_n^1)^2 + (sum
a_n^2)^2)``.

Parameters ``p``: ``p[0]`` = number of modes N, ``p[1]`` = g, then for each mode
``omega_n, zeta_n, H_n, gamma_n``. States (4N): ``q_11, q_12, ..., q_N1, q_N2`` [m],
then their rates in the same order [m/s].
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["rhs_multimode"]


@njit(cache=True, error_model="numpy", inline="always")
def rhs_multimode(
    t: float, x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> None:
    """Right-hand side of the N-mode linear reference (``out`` shape (4N,))."""
    n = int(p[0])
    g = p[1]
    s1 = u[13] + g * u[16]
    s2 = u[14] + g * u[17]
    s3 = u[15] + g * u[18]
    w1 = u[19]
    w2 = u[20]
    wd1 = u[21]
    wd2 = u[22]
    w11 = w1 * w1
    w22 = w2 * w2
    w12 = w1 * w2
    ww = w11 + w22
    for i in range(n):
        w = p[2 + 4 * i]
        z = p[3 + 4 * i]
        H = p[4 + 4 * i]
        wg = w * w / g
        q1 = x[2 * i]
        q2 = x[2 * i + 1]
        v1 = x[2 * n + 2 * i]
        v2 = x[2 * n + 2 * i + 1]
        kap = -wg * (s3 - ww * H)
        out[2 * i] = v1
        out[2 * i + 1] = v2
        out[2 * n + 2 * i] = (
            -2.0 * z * w * v1 + (kap + w22) * q1 - w12 * q2 - H * wd2 - s1
        )
        out[2 * n + 2 * i + 1] = (
            -2.0 * z * w * v2 + (kap + w11) * q2 - w12 * q1 + H * wd1 - s2
        )
