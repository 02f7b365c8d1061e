"""Compiled (numba) kernels of the seeded segmentation's per-frame bookkeeping.

The same arithmetic as the NumPy form they replace in :mod:`sloshlab.vision.segment`
(the per-channel median of the reference pixels, the top of the liquid run connected to
each seed column's bottom, the threshold edge), bit for bit: the NumPy form created about
twenty small temporaries per frame, and on this project's virtual machines each costs
more than the work it holds. Compiled once and cached on disk (``cache=True``).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["median_color", "median_gains", "seeded_runs", "threshold_edges"]


@njit(cache=True)
def median_color(px: NDArray[np.uint8]) -> NDArray[np.float64]:
    """Return ``numpy.median(px, axis=0)`` of (n, 3) uint8 pixels, n >= 1, shape (3,).

    The median of an even count is the mean of the two middle values, as
    :func:`numpy.median` takes it.
    """
    n = px.shape[0]
    out = np.empty(3)
    hist = np.zeros(256, np.int64)
    lo_rank, hi_rank = (n - 1) // 2, n // 2  # the middle ranks (0-based)
    for c in range(3):
        hist[:] = 0
        for i in range(n):
            hist[px[i, c]] += 1
        lo = hi = -1
        seen = 0
        for v in range(256):
            seen += hist[v]
            if lo < 0 and seen > lo_rank:
                lo = v
            if seen > hi_rank:
                hi = v
                break
        out[c] = float(hi) if n % 2 else (float(lo) + float(hi)) / 2.0
    return out


@njit(cache=True)
def median_gains(px: NDArray[np.uint8], grey: float) -> NDArray[np.float64]:
    """Return ``diag(grey / max(median(px, axis=0), 1))``, shape (3, 3).

    ``px`` is (n, 3) uint8 with n >= 1 (see :func:`median_color`).
    """
    med = median_color(px)
    out = np.zeros((3, 3))
    for c in range(3):
        out[c, c] = grey / max(med[c], 1.0)
    return out


@njit(cache=True)
def seeded_runs(
    mc: NDArray[np.uint8],
    seeds: NDArray[np.bool_],
    cols: NDArray[np.intp],
    rows: NDArray[np.int64],
) -> tuple[int, int, int, int, int]:
    """Top row of the liquid run connected to the bottom of each seeded column.

    For each column ``j`` of the closed mask ``mc`` (h, w) with ``seeds[j]`` whose
    bottom row is liquid (non-zero), in order: ``cols[k] = j`` and ``rows[k]`` = one
    plus the lowest non-liquid row of the column (0 if none).

    Returns
    -------
    tuple of int
        The count ``n`` of such columns; the smallest ``rows[k]``; the sum of ``cols[k]``
        and the count over the columns where it is reached; the sum of ``rows[:n]``.
    """
    h, w = mc.shape
    n = 0
    top = h + 1
    col_sum = 0
    col_count = 0
    row_sum = 0
    for j in range(w):
        if seeds[j] and mc[h - 1, j] != 0:
            r = 0
            for i in range(h - 1, -1, -1):
                if mc[i, j] == 0:
                    r = i + 1
                    break
            cols[n] = j
            rows[n] = r
            n += 1
            row_sum += r
            if r < top:
                top, col_sum, col_count = r, j, 1
            elif r == top:
                col_sum += j
                col_count += 1
    return n, top, col_sum, col_count, row_sum


@njit(cache=True)
def threshold_edges(
    s: NDArray[np.uint8],
    rows_b: NDArray[np.int64],
    local: NDArray[np.intp],
    r0: int,
    thr: np.float32,
    y0: int,
    step: int,
    c0: float,
    a: int,
    edge: NDArray[np.float32],
) -> None:
    """Write the threshold edge of each column into ``edge[a + local]``.

    ``s`` is the saturation of the crop's rows from ``r0`` down, ``rows_b`` the first
    liquid row of each column in it: the sub-pixel row where the saturation crosses
    ``thr`` between that row and the one above, in float32 as the NumPy form computes
    it, then ``y0 + step * sub + c0`` (full-frame rows) in float64.
    """
    for k in range(local.size):
        j = local[k]
        row = rows_b[k] + r0
        above = max(row - 1, 0)
        s1 = np.float32(s[rows_b[k], j])
        s0 = np.float32(s[above - r0, j])
        den = s1 - s0
        frac = (thr - s0) / den if den > 0 else np.float32(0.5)
        frac = min(max(frac, np.float32(0.0)), np.float32(1.0))
        sub = float(above) + float(frac) * float(row - above)
        edge[a + j] = np.float32(y0 + step * sub + c0)
