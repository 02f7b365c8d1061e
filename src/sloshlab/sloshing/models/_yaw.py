"""Liquid yaw shared by the Schoenflies right-hand sides (SMD and YX pendulum).

The liquid's yaw angle ``thl`` (``p[8]`` = yaw_mode, see :mod:`.smd`): ``none`` (0)
keeps ``thl = 0``; ``lag`` (1) carries ``thl, thl'`` as states 4 and 5 with
``J thl'' = k (th' - thl')``; ``follow`` (2) takes the container yaw from the inputs.
One compiled function, inlined into each right-hand side at Numba-IR level (so it
takes the caller's floating-point flags).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["liquid_yaw"]


@njit(cache=True, error_model="numpy", inline="always")
def liquid_yaw(
    x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray
) -> tuple[float, float, float, float]:
    """Return the liquid yaw terms and write the yaw state derivatives ``out[4:6]``.

    Parameters
    ----------
    x : ndarray, shape (6,)
        State; ``x[4], x[5]`` are ``thl`` [rad] and ``thl'`` [rad/s] in lag mode.
    u : ndarray, shape (13,)
        Inputs (layout in :mod:`.smd`): ``u[3:6]`` container yaw and derivatives,
        ``u[9], u[10]`` its cosine and sine.
    p : ndarray
        Parameters; ``p[7]`` is ``k/J`` [1/s], ``p[8]`` the yaw mode (0, 1, 2).
    out : ndarray, shape (6,)
        Derivative being written; entries 4 and 5 are set here.

    Returns
    -------
    cos_thl, sin_thl : float
        Cosine and sine of the liquid yaw.
    thl_rate : float
        Liquid yaw rate [rad/s].
    thl_acc : float
        Liquid yaw acceleration [rad/s^2].
    """
    mode = int(p[8])
    if mode == 0:
        out[4] = 0.0
        out[5] = 0.0
        return 1.0, 0.0, 0.0, 0.0
    if mode == 1:
        thl = x[4]
        thdl = x[5]
        thddl = p[7] * (u[4] - thdl)
        out[4] = thdl
        out[5] = thddl
        return math.cos(thl), math.sin(thl), thdl, thddl
    out[4] = 0.0
    out[5] = 0.0
    return u[9], u[10], u[4], u[5]
