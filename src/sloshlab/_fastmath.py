"""Vectorised sine and cosine together, for the kinematics hot paths.

NumPy 2's float64 ``np.sin``/``np.cos`` call scalar libm (about 16 ns per element on this
project's machines), which would dominate batched FK/IK. :func:`sincos` computes both
with the classic fdlibm scheme: Cody-Waite reduction by pi/2 in three parts, then the
fdlibm minimax kernels ``__kernel_sin``/``__kernel_cos`` on [-pi/4, pi/4]. The error is
below 2e-16 absolute for |x| <= 1e5 rad (tested against ``np.sin``/``np.cos``); joint
angles never exceed 50 rad.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["sincos"]

_TWO_OVER_PI = 6.36619772367581382433e-01
# pi/2 split into three parts (fdlibm pio2_1, pio2_2, pio2_2t).
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_2T = 2.02226624879595063154e-21
# fdlibm __kernel_sin coefficients.
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
# fdlibm __kernel_cos coefficients.
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888887411295958e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


def sincos(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(sin(x), cos(x))`` for a float64 array ``x`` [rad] (|x| <= 1e5)."""
    n = np.rint(x * _TWO_OVER_PI)
    r = x - n * _PIO2_1
    r -= n * _PIO2_2
    r -= n * _PIO2_2T
    z = r * r
    s = r + (r * z) * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = (
        1.0
        - 0.5 * z
        + (z * z) * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    )
    # Quadrant k = n mod 4 with float arithmetic only: masks become 0.0/1.0 factors, so
    # each output is one exact product plus an exact zero (np.where and boolean
    # indexing cost 10x more here).
    k = n - 4.0 * np.floor(n * 0.25)
    odd = np.abs(k - 2.0) == 1.0  # k in {1, 3}: sine and cosine swap
    w_odd = odd.astype(np.float64)
    w_even = 1.0 - w_odd
    sign_sin = 1.0 - 2.0 * (k >= 2.0)
    sign_cos = 1.0 - 2.0 * (np.abs(k - 1.5) == 0.5)  # k in {1, 2}
    sin_out = (s * w_even + c * w_odd) * sign_sin
    cos_out = (c * w_even + s * w_odd) * sign_cos
    return sin_out, cos_out
