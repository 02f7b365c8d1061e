"""Integrators: batched fixed-step RK4 on the input sampling, and an adaptive option.

The fixed-step integrator advances every member of a batch with the classical RK4
scheme on the trajectory's own grid. Inputs at the half steps come from the 4-point
cubic midpoint ``(-u[k-1] + 9 u[k] + 9 u[k+1] - u[k+2]) / 16`` (4th-order accurate, so
the scheme keeps its order; linear at the two ends). The loop runs in one compiled
function (numba) over the batch and the time steps; it stops a member at the first
non-finite state or a displacement beyond its limit and reports the step.

The adaptive option calls :func:`scipy.integrate.solve_ivp` on the same compiled
right-hand side with inputs interpolated by a cubic spline.
"""

from __future__ import annotations

import hashlib
import sys
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from sloshlab.errors import ShapeError
from sloshlab.sloshing.models.multimode import rhs_multimode
from sloshlab.sloshing.models.nonlinear_modal import rhs_nmm
from sloshlab.sloshing.models.pendulum import (
    rhs_pend_planar,
    rhs_pend_yx_schoen,
    rhs_pend_yx_tilt,
    rhs_pend_zy,
)
from sloshlab.sloshing.models.pendulum_spatial import rhs_pend_6d
from sloshlab.sloshing.models.smd import rhs_smd_schoen, rhs_smd_tilt
from sloshlab.sloshing.motion import N_INPUTS, ContainerMotion

__all__ = [
    "MODEL_IDS",
    "N_INPUTS",
    "fill_inputs",
    "midpoint_inputs",
    "rhs",
    "rk4_batch",
    "solve_adaptive",
]

#: Integer ids of the right-hand sides in the compiled dispatcher.
MODEL_IDS = {
    "smd_schoen": 0,
    "smd_tilt": 1,
    "pend_yx_schoen": 2,
    "pend_yx_tilt": 3,
    "pend_planar": 4,
    "pend_zy": 5,
    "multimode": 6,
    "nmm": 7,
    "pend_6d": 8,
}
#: Models that read the twist-free frame inputs (columns 13-22 of ``U``); the others
#: read columns 0-12 only, and the integrator interpolates only those at the half steps
#: (the ids are repeated as literals in :func:`_rk4_one`).
FRAME_MODEL_IDS = (MODEL_IDS["multimode"], MODEL_IDS["pend_6d"])


@njit(cache=True, error_model="numpy", inline="always")
def rhs(
    model_id: int,
    t: float,
    x: np.ndarray,
    u: np.ndarray,
    p: np.ndarray,
    out: np.ndarray,
) -> None:
    """Dispatch to the right-hand side ``model_id`` (see :data:`MODEL_IDS`)."""
    if model_id == 0:
        rhs_smd_schoen(t, x, u, p, out)
    elif model_id == 1:
        rhs_smd_tilt(t, x, u, p, out)
    elif model_id == 2:
        rhs_pend_yx_schoen(t, x, u, p, out)
    elif model_id == 3:
        rhs_pend_yx_tilt(t, x, u, p, out)
    elif model_id == 4:
        rhs_pend_planar(t, x, u, p, out)
    elif model_id == 5:
        rhs_pend_zy(t, x, u, p, out)
    elif model_id == 6:
        rhs_multimode(t, x, u, p, out)
    elif model_id == 8:
        rhs_pend_6d(t, x, u, p, out)
    else:
        rhs_nmm(t, x, u, p, out)


def midpoint_inputs(U: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return inputs at the half steps, shape ``(..., n_steps - 1, n_inputs)``."""
    mid = 0.5 * (U[..., 1:, :] + U[..., :-1, :])
    if U.shape[-2] >= 4:
        mid[..., 1:-1, :] = (
            -U[..., :-3, :]
            + 9.0 * U[..., 1:-2, :]
            + 9.0 * U[..., 2:-1, :]
            - U[..., 3:, :]
        ) / 16.0
    return mid


@njit(cache=True, error_model="numpy")
def _rk4_one(
    model_id: int,
    t0: float,
    dt: float,
    U: np.ndarray,
    x0: np.ndarray,
    p: np.ndarray,
    out: np.ndarray,
    n_check: int,
    limit: float,
) -> int:
    n = x0.shape[0]
    n_steps = U.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    xs = np.empty(n)
    n_in = U.shape[1]
    um = np.zeros(n_in)
    # the half-step inputs a model reads: columns 13-22 (frame models) or 0-12
    j0 = 0
    if model_id == 6 or model_id == 8:
        j0 = 13
    else:
        n_in = min(n_in, 13)
    x = x0.copy()
    for j in range(n):
        out[0, j] = x[j]
    for i in range(n_steps - 1):
        t = t0 + i * dt
        if 0 < i < n_steps - 2:
            for j in range(j0, n_in):
                um[j] = (
                    9.0 * (U[i, j] + U[i + 1, j]) - U[i - 1, j] - U[i + 2, j]
                ) / 16.0
        else:
            for j in range(j0, n_in):
                um[j] = 0.5 * (U[i, j] + U[i + 1, j])
        rhs(model_id, t, x, U[i], p, k1)
        for j in range(n):
            xs[j] = x[j] + 0.5 * dt * k1[j]
        rhs(model_id, t + 0.5 * dt, xs, um, p, k2)
        for j in range(n):
            xs[j] = x[j] + 0.5 * dt * k2[j]
        rhs(model_id, t + 0.5 * dt, xs, um, p, k3)
        for j in range(n):
            xs[j] = x[j] + dt * k3[j]
        rhs(model_id, t + dt, xs, U[i + 1], p, k4)
        bad = False
        for j in range(n):
            x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            if not np.isfinite(x[j]):
                bad = True
            out[i + 1, j] = x[j]
        for j in range(n_check):
            if abs(x[j]) > limit:
                bad = True
        if bad:
            return i + 1
    return -1


@njit(cache=True, error_model="numpy")
def _member(b: int, n: int) -> int:
    """Row of a broadcast operand (``n`` rows: 1 or the batch size) for member ``b``.

    The one indexing rule of both batch drivers: row 0 when the operand is shared,
    row ``b`` otherwise. Branch-free on purpose: ``prange`` indices are unsigned, and
    numba unifies an unsigned and a signed branch result to float64.
    """
    return b * (n != 1)


@njit(cache=True, error_model="numpy", parallel=True)
def _rk4_many(
    model_id: int,
    t0: float,
    dt: float,
    U: np.ndarray,
    X0: np.ndarray,
    P: np.ndarray,
    out: np.ndarray,
    n_check: int,
    limit: float,
    fail: np.ndarray,
) -> None:
    n_batch = out.shape[0]
    bu = U.shape[0]
    bp = P.shape[0]
    for b in prange(n_batch):
        fail[b] = _rk4_one(
            model_id,
            t0,
            dt,
            U[_member(b, bu)],
            X0[b],
            P[_member(b, bp)],
            out[b],
            n_check,
            limit,
        )


@njit(cache=True, error_model="numpy")
def _rk4_serial(
    model_id: int,
    t0: float,
    dt: float,
    U: np.ndarray,
    X0: np.ndarray,
    P: np.ndarray,
    out: np.ndarray,
    n_check: int,
    limit: float,
    fail: np.ndarray,
) -> None:
    n_batch = out.shape[0]
    bu = U.shape[0]
    bp = P.shape[0]
    for b in range(n_batch):
        fail[b] = _rk4_one(
            model_id,
            t0,
            dt,
            U[_member(b, bu)],
            X0[b],
            P[_member(b, bp)],
            out[b],
            n_check,
            limit,
        )


@njit(cache=True, error_model="numpy")
def _fill_inputs(
    acc: np.ndarray,
    yaw: np.ndarray,
    yaw_rate: np.ndarray,
    yaw_acc: np.ndarray,
    tilt: np.ndarray,
    tilt_rate: np.ndarray,
    tilt_acc: np.ndarray,
    nx: float,
    ny: float,
    frame: np.ndarray,
    frame_rate: np.ndarray,
    frame_acc: np.ndarray,
    has_frame: bool,
    out: np.ndarray,
) -> None:
    for i in range(out.shape[0]):
        out[i, 0] = ny * acc[i, 0] - nx * acc[i, 1]
        out[i, 1] = nx * acc[i, 0] + ny * acc[i, 1]
        out[i, 2] = acc[i, 2]
        out[i, 3] = yaw[i]
        out[i, 4] = yaw_rate[i]
        out[i, 5] = yaw_acc[i]
        out[i, 6] = tilt[i]
        out[i, 7] = tilt_rate[i]
        out[i, 8] = tilt_acc[i]
        out[i, 9] = np.cos(yaw[i])
        out[i, 10] = np.sin(yaw[i])
        cp = np.cos(tilt[i])
        sp = np.sin(tilt[i])
        out[i, 11] = cp
        out[i, 12] = sp
        if has_frame:
            for j in range(3):
                out[i, 13 + j] = (
                    acc[i, 0] * frame[i, 0, j]
                    + acc[i, 1] * frame[i, 1, j]
                    + acc[i, 2] * frame[i, 2, j]
                )
                out[i, 16 + j] = frame[i, 2, j]
            out[i, 19] = frame_rate[i, 0]
            out[i, 20] = frame_rate[i, 1]
            out[i, 21] = frame_acc[i, 0]
            out[i, 22] = frame_acc[i, 1]
        else:
            out[i, 13] = out[i, 0] * cp - out[i, 2] * sp
            out[i, 14] = out[i, 1]
            out[i, 15] = out[i, 0] * sp + out[i, 2] * cp
            out[i, 16] = -sp
            out[i, 17] = 0.0
            out[i, 18] = cp
            out[i, 19] = 0.0
            out[i, 20] = tilt_rate[i]
            out[i, 21] = 0.0
            out[i, 22] = tilt_acc[i]


def model_sources_key(sources: Iterable[Path]) -> str:
    """SHA-256 over the names and contents of ``sources`` (sorted), as hex."""
    digest = hashlib.sha256()
    for path in sorted(Path(p).resolve() for p in sources):
        digest.update(path.name.encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def key_cache_on_sources(dispatchers: Sequence[Any], sources: Iterable[Path]) -> bool:
    """Flush the numba caches of ``dispatchers`` unless they were built from ``sources``.

    numba keys a cached function on its own file's time stamp only, while the model
    right-hand sides are inlined from other files: an edited model would keep running
    its old compiled code. This stores the hash of the model sources beside the cache
    (numba's own cache directory, so ``NUMBA_CACHE_DIR`` is honoured) and empties the
    caches when the hash differs. It must run before the first call.

    Parameters
    ----------
    dispatchers : sequence of numba dispatchers
        Functions compiled with ``cache=True`` whose machine code inlines ``sources``.
    sources : iterable of Path
        The source files the compiled code depends on.

    Returns
    -------
    bool
        True when the caches were flushed (new or changed sources).
    """
    key = model_sources_key(sources)
    caches = [
        c
        for c in (getattr(d, "_cache", None) for d in dispatchers)
        if c is not None and hasattr(c, "cache_path")
    ]
    if not caches:
        return False
    tag = f"py{sys.version_info[0]}{sys.version_info[1]}"
    stamp = Path(caches[0].cache_path) / f"integrate.models-{tag}.sha256"
    try:
        if stamp.is_file() and stamp.read_text().strip() == key:
            return False
        for cache in caches:
            cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(key + "\n")
    except OSError as err:  # an unwritable cache: never load code of unknown origin
        for cache in caches:
            cache.disable()
        msg = (
            f"numba cache {stamp.parent} is not writable ({err}); compiling without it"
        )
        warnings.warn(msg, RuntimeWarning, stacklevel=2)
    return True


#: Files whose code is inlined into the compiled driver (the cache is keyed on them).
MODEL_SOURCES = tuple(sorted((Path(__file__).resolve().parent / "models").glob("*.py")))

key_cache_on_sources(
    (rhs, _member, _rk4_one, _rk4_many, _rk4_serial, _fill_inputs), MODEL_SOURCES
)


def fill_inputs(motion: ContainerMotion, out: NDArray[np.float64]) -> None:
    """Write ``motion.model_inputs()`` into ``out`` (shape (n_steps, 23)), compiled."""
    if out.shape != (motion.n_steps, N_INPUTS):
        msg = (
            f"fill_inputs: out has shape {out.shape}; it must be "
            f"({motion.n_steps}, {N_INPUTS})"
        )
        raise ShapeError(msg)
    a = np.ascontiguousarray
    has = (
        motion.frame is not None
        and motion.frame_rate is not None
        and motion.frame_acc is not None
    )
    _fill_inputs(
        a(motion.acc),
        a(motion.yaw),
        a(motion.yaw_rate),
        a(motion.yaw_acc),
        a(motion.tilt),
        a(motion.tilt_rate),
        a(motion.tilt_acc),
        float(motion.tilt_axis[0]),
        float(motion.tilt_axis[1]),
        a(motion.frame) if motion.frame is not None else _NO_FRAME,
        a(motion.frame_rate) if motion.frame_rate is not None else _NO_RATE,
        a(motion.frame_acc) if motion.frame_acc is not None else _NO_RATE,
        has,
        out,
    )


_NO_FRAME = np.zeros((0, 3, 3))
_NO_RATE = np.zeros((0, 2))


def rk4_batch(
    model_id: int,
    t0: float,
    dt: float,
    U: NDArray[np.float64],
    X0: NDArray[np.float64],
    P: NDArray[np.float64],
    *,
    n_check: int,
    limit: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Integrate a batch with fixed-step RK4 on the input grid.

    Parameters
    ----------
    model_id : int
        Right-hand side (see :data:`MODEL_IDS`).
    t0, dt : float
        Start time and step [s].
    U : ndarray, shape (B_u, n_steps, n_inputs)
        Inputs at the grid points; ``B_u`` is 1 (shared) or the batch size B.
    X0 : ndarray, shape (B, n_states)
        Initial states.
    P : ndarray, shape (B_p, n_params)
        Parameters; ``B_p`` is 1 (shared) or the batch size B.
    n_check : int
        Number of leading states checked against ``limit``.
    limit : float
        Largest admissible magnitude of those states.

    Returns
    -------
    states : ndarray, shape (B, n_steps, n_states)
    fail : ndarray, shape (B,)
        Index of the first bad sample per member, -1 where none.

    Raises
    ------
    ShapeError
        When ``U`` or ``P`` has neither 1 nor B rows.
    """
    U = np.ascontiguousarray(U, dtype=np.float64)
    X0 = np.ascontiguousarray(X0, dtype=np.float64)
    P = np.ascontiguousarray(P, dtype=np.float64)
    B = X0.shape[0]
    if U.ndim != 3 or (int(model_id) in FRAME_MODEL_IDS and U.shape[2] < N_INPUTS):
        msg = (
            f"rk4_batch: U has shape {U.shape}; model id {model_id} needs "
            f"(B_u, n_steps, {N_INPUTS}) (ContainerMotion.model_inputs)"
        )
        raise ShapeError(msg)
    for name, rows in (("U", U.shape[0]), ("P", P.shape[0])):
        if rows not in (1, B):
            msg = (
                f"rk4_batch: {name} has {rows} rows; it must have 1 (shared by every "
                f"member) or one per member ({B})"
            )
            raise ShapeError(msg)
    out = np.zeros((B, U.shape[1], X0.shape[1]))
    fail = np.full(B, -1, dtype=np.int64)
    runner = _rk4_many if B >= 8 else _rk4_serial
    runner(
        int(model_id),
        float(t0),
        float(dt),
        U,
        X0,
        P,
        out,
        int(n_check),
        float(limit),
        fail,
    )
    return out, fail


def solve_adaptive(
    model_id: int,
    t: NDArray[np.float64],
    U: NDArray[np.float64],
    x0: NDArray[np.float64],
    p: NDArray[np.float64],
    *,
    method: str = "RK45",
    rtol: float = 1e-8,
    atol: float = 1e-12,
) -> tuple[NDArray[np.float64], bool, str]:
    """Integrate one member with :func:`scipy.integrate.solve_ivp` on the same RHS.

    Inputs between the samples come from a cubic spline of ``U`` (shape
    ``(n_steps, 9)``). Returns the states at ``t`` (shape ``(n_steps, n_states)``),
    the success flag and the solver message.
    """
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(t, U, axis=0)
    out = np.empty(x0.shape[0])
    mid = int(model_id)

    def fun(tt: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        rhs(mid, tt, x, spline(tt), p, out)
        return out.copy()

    sol = solve_ivp(
        fun,
        (float(t[0]), float(t[-1])),
        x0,
        method=method,
        t_eval=t,
        rtol=rtol,
        atol=atol,
    )
    y = sol.y.T if sol.success else np.full((t.shape[0], x0.shape[0]), np.nan)
    if sol.success and y.shape[0] != t.shape[0]:
        return y, False, "solver stopped early"
    return y, bool(sol.success), str(sol.message)
