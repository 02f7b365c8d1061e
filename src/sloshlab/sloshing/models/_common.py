"""Pieces shared by the model right-hand sides (compiled and inlined with them)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def liquid_yaw(
    mode: int, x: np.ndarray, u: np.ndarray, kj: float, out: np.ndarray
) -> tuple[float, float, float]:
    """Liquid yaw angle, rate and acceleration [rad, rad/s, rad/s^2].

    Writes the derivatives of states 4-5 (liquid yaw and its rate) into ``out``.

    ``mode`` 0: no liquid yaw (states 4-5 stay 0); 1: viscous lag behind the container,
    ``theta_l'' = k (theta_c' - theta_l')`` (thesis P1/L1/NL1 "k" coupling); 2: the liquid
    turns with the container (P2), taken from the inputs ``u[3:6]``.
    """
    if mode == 0:
        out[4] = 0.0
        out[5] = 0.0
        return 0.0, 0.0, 0.0
    if mode == 1:
        thdl = x[5]
        thddl = kj * (u[4] - thdl)
        out[4] = thdl
        out[5] = thddl
        return x[4], thdl, thddl
    out[4] = 0.0
    out[5] = 0.0
    return u[3], u[4], u[5]
