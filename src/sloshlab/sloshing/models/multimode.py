"""Multi-mode linear potential-flow reference (reference ``sloshing_models.md`` §5).

Inviscid, irrotational, small-amplitude flow in an upright cylinder; the free surface is
``eta(r, th, t) = sum_n (a_n^x cos th + a_n^y sin th) J1(xi_n r/R)/J1(xi_n)`` with the
wall elevations ``a_n = gamma_n q_n``, ``gamma_n = (omega_n^2/g) 2R/(xi_n^2 - 1)``. Each
mode is one linear oscillator::

    q_n,x'' = -2 zeta_n w_n q_n,x' + [-(w_n^2/g) g_ax + psi'^2] q_n,x - H_n psi''
              - (ax cos psi - az sin psi) + g sin psi
    q_n,y'' = -2 zeta_n w_n q_n,y' - (w_n^2/g) g_ax q_n,y - ay

with ``g_ax = (g + az) cos psi + ax sin psi - psi'^2 H_n``. For an upright container
(``psi = 0``) this is exactly ``a_n'' + 2 zeta w a_n' + w_n^2 (1 + az/g) a_n =
-(w_n^2/g) 2R/(xi_n^2 - 1) a_x`` of §5 (damping added ad hoc). For a container pitching
about O, linear potential flow gives the pitch forcing ``-(w_n^2/g) c_n H_n psi''`` with
``H_n = h - z_O - (2R/xi_n) tanh(xi_n h/(2R))`` (derivation in
``docs/notes/issue-4.md``); the finite-angle gravity projection is kept as in the SMD.
The wall maximum is ``sqrt((sum a_n^x)^2 + (sum a_n^y)^2)``.

Parameters ``p``: ``p[0]`` = number of modes N, ``p[1]`` = g, then for each mode
``omega_n, zeta_n, H_n, gamma_n``. States (4N): ``q_1x, q_1y, ..., q_Nx, q_Ny`` [m], then
their rates in the same order [m/s].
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
    ax = u[0]
    ay = u[1]
    az = u[2]
    psd = u[7]
    psdd = u[8]
    cp = u[11]
    sp = u[12]
    fx0 = -(ax * cp - az * sp) + g * sp
    g0 = (g + az) * cp + ax * sp
    for i in range(n):
        w = p[2 + 4 * i]
        z = p[3 + 4 * i]
        H = p[4 + 4 * i]
        wg = w * w / g
        qx = x[2 * i]
        qy = x[2 * i + 1]
        vx = x[2 * n + 2 * i]
        vy = x[2 * n + 2 * i + 1]
        kap = -wg * (g0 - psd * psd * H)
        out[2 * i] = vx
        out[2 * i + 1] = vy
        out[2 * n + 2 * i] = -2.0 * z * w * vx + (kap + psd * psd) * qx - H * psdd + fx0
        out[2 * n + 2 * i + 1] = -2.0 * z * w * vy + kap * qy - ay
