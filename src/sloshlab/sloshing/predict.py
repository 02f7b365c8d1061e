"""Sloshing-height prediction with the model zoo: ``predict`` and ``predict_batch``.

Model names follow the thesis (§4.4.1) plus the variants of the issue:

=============  =================================================  ==============
name           model                                              height
=============  =================================================  ==============
P1             YX spherical pendulum, liquid yaw by viscous lag   PEN-tan
P2             YX spherical pendulum, liquid yaw = container yaw  PEN-tan
L1             linear SMD, translation + paraboloid R^2 th'^2/4g  gamma_L r + par
L2             linear SMD, translation only                       gamma_L r
NL1            nonlinear SMD + paraboloid                         gamma_NL r + par
NL2            nonlinear SMD, translation only                    gamma_NL r
Ltilt          linear tilting SMD                                 gamma_L r
NLtilt         nonlinear tilting SMD (corrected gyroscopic term)  gamma_NL r
Ptilt          YX spherical tilting pendulum, pivot at its        PEN-tan
               physical height above the tilt centre
multimode      N-mode linear potential flow (translation + tilt   wall maximum
               about any, turning, axis)
P6D            spherical pendulum, moving pivot, general          PEN-tan
               orientation (tilt about any axis)
NMM            5-mode nonlinear multimodal potential flow         wall crest
               (Bateman-Luke; (1,1), (0,1), (2,1) modes; swirl);
               experimental, not in MODEL_NAMES
Lk, NLk        linear / nonlinear SMD with viscous liquid yaw     gamma r
PL, PNL        planar pendulum, linear / nonlinear (along x_m)    R |tan th|
Ptilt_planar   planar tilting pendulum, eq. 2.6                   R |tan th|
PYX            YX spherical pendulum, no yaw                      PEN-tan
PZY            ZY spherical pendulum (1st parametrisation)        R |tan th|
=============  =================================================  ==============

Pendulum heights (``height=`` option): ``"tan"`` = ``R tan(beta)`` with ``cos beta =
cos phy cos phx`` (exact wall maximum of the plane; thesis eq. 2.12-2.16 corrected),
``"rad"`` = ``K sqrt(sin^2 phy cos^2 phx + sin^2 phx)``, ``"vert"`` = ``K sqrt(2(1 -
cos phx cos phy))`` with ``K = 2R/(xi^2 - 1)``. SMD heights: ``"gamma_l"`` or
``"gamma_nl"``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sloshlab.errors import ConfigError, LimitError, SimulationError
from sloshlab.sloshing._heights import _outputs
from sloshlab.sloshing._specs import (
    _STATE_NAMES,
    ANGLE_LIMIT,
    DEFAULT_METHOD,
    DISPLACEMENT_LIMIT,
    EXPERIMENTAL_MODEL_NAMES,
    MAX_OMEGA_DT,
    MODEL_NAMES,
    _limits,
    _n_states,
    _params,
    _Spec,
    _spec,
)
from sloshlab.sloshing.container import Container
from sloshlab.sloshing.motion import ContainerMotion

_T = TypeVar("_T")

__all__ = [
    "EXPERIMENTAL_MODEL_NAMES",
    "MODEL_NAMES",
    "PredictOptions",
    "SloshResult",
    "predict",
    "predict_batch",
]


@dataclass(frozen=True, slots=True)
class PredictOptions:
    """Options of :func:`predict` and :func:`predict_batch`, checked once.

    Both functions take these fields as keyword arguments too (``n_modes=8``), or a
    whole set as ``options=``; keywords given with ``options`` override its fields.

    Parameters
    ----------
    method : str, optional
        "rk4" (default; "adaptive" for PZY, see :data:`DEFAULT_METHOD`), "adaptive"
        (solve_ivp RK45), or a solve_ivp method name ("DOP853", "Radau", ...).
    rtol, atol : float
        Tolerances of the adaptive solver (1e-8, 1e-12), finite and > 0.
    height : str, optional
        Height formula (see the module docstring); default the model's own.
    extend : float
        Rest appended after the motion [s], finite and >= 0.
    centre_height : float
        Tilt centre above the container bottom [m].
    pivot : {"geometric", "centred"}
        Pivot of the tilting pendulums and SMDs.
    dx : float
        Offset of the planar pendulum's pivot along x, eq. 2.6 [m].
    n_modes : int, optional
        Modes of ``multimode`` (default ``container.n_modes``), >= 1.
    x0 : array_like, shape (n_states,), optional
        Initial state (its length is checked against the model's states); kept as a
        tuple of floats.
    ignore_errors : bool
        Return ``success=False`` (NaN after the failure) instead of raising.
    linear : bool, optional
        True: the small-amplitude form of the model, False: its nonlinear form.

    Raises
    ------
    ConfigError
        A value outside the ranges above (the name and the value in the message).

    Examples
    --------
    >>> from sloshlab.sloshing import PredictOptions
    >>> PredictOptions(n_modes=8, extend=1.0).n_modes
    8
    """

    method: str | None = None
    rtol: float = 1e-8
    atol: float = 1e-12
    height: str | None = None
    extend: float = 0.0
    centre_height: float = 0.0
    pivot: str = "geometric"
    dx: float = 0.0
    n_modes: int | None = None
    x0: ArrayLike | None = None
    ignore_errors: bool = False
    linear: bool | None = None

    def __post_init__(self) -> None:
        for name in ("method", "height"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, str) or not v):
                msg = f"{name} must be a non-empty string or None, got {v!r}"
                raise ConfigError(msg)
        for name in ("rtol", "atol"):
            v = getattr(self, name)
            if not _real(v) or not v > 0 or not math.isfinite(v):
                msg = f"{name} must be a finite tolerance > 0, got {v!r}"
                raise ConfigError(msg)
        if not _real(self.extend) or self.extend < 0 or not math.isfinite(self.extend):
            msg = f"extend must be a finite duration >= 0 [s], got {self.extend}"
            raise ConfigError(msg)
        for name in ("centre_height", "dx"):
            v = getattr(self, name)
            if not _real(v) or not math.isfinite(v):
                msg = f"{name} must be a finite length [m], got {v!r}"
                raise ConfigError(msg)
        if self.pivot not in ("geometric", "centred"):
            msg = f"pivot must be 'geometric' or 'centred', got {self.pivot!r}"
            raise ConfigError(msg)
        n = self.n_modes
        if n is not None and (
            isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1
        ):
            msg = f"n_modes must be an integer >= 1, got {n!r}"
            raise ConfigError(msg)
        if self.x0 is not None:
            try:
                arr = np.asarray(self.x0, dtype=np.float64)
            except (TypeError, ValueError) as err:
                msg = f"x0 must be a sequence of numbers, got {self.x0!r}"
                raise ConfigError(msg) from err
            if arr.ndim != 1:
                msg = f"Expected x0 with shape (n_states,), got shape {arr.shape}"
                raise ConfigError(msg)
            object.__setattr__(self, "x0", tuple(float(v) for v in arr))


def _real(v: object) -> bool:
    """Whether ``v`` is a real number (not a bool)."""
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(
        v, bool
    )


_OPTION_NAMES = frozenset(f.name for f in fields(PredictOptions))


def _options(
    func: str, options: PredictOptions | None, overrides: dict[str, Any]
) -> PredictOptions:
    """Return the options of one call: ``options`` or the defaults, with ``overrides``."""
    if options is not None and not isinstance(options, PredictOptions):
        msg = f"options must be a PredictOptions, got {type(options).__name__}"
        raise ConfigError(msg)
    for name in overrides:
        if name not in _OPTION_NAMES:
            msg = (
                f"{func}() got an unexpected keyword argument {name!r}; the options "
                f"are {', '.join(f.name for f in fields(PredictOptions))}"
            )
            raise TypeError(msg)
    if options is None:
        return PredictOptions(**overrides)
    return replace(options, **overrides) if overrides else options


@dataclass(frozen=True, slots=True)
class SloshResult:
    """Predicted sloshing of one motion with one model.

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Time [s] (the input motion's time, extended by ``extend`` if requested).
    eta : ndarray, shape (n_steps,)
        Sloshing height at the wall [m] (>= 0; NaN after a failure with
        ``ignore_errors=True``).
    direction : ndarray, shape (n_steps,)
        World azimuth of the highest wall point [rad] (of its direction from the
        container axis, projected on the world x-y plane when the container is
        tilted); NaN where the surface is flat.
    states : ndarray, shape (n_steps, n_states)
        Model states (see ``state_names``).
    state_names : tuple of str
        Names of the state columns.
    model : str
        Model name.
    extra : dict of str to ndarray
        Further outputs, shape (n_steps,) each (e.g. ``eta_parabola`` [m]).
    success : bool
        False if the integration failed and ``ignore_errors`` was set.
    message : str
        Why it failed, or ``""``.
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    direction: NDArray[np.float64]
    states: NDArray[np.float64]
    state_names: tuple[str, ...]
    model: str
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    success: bool = True
    message: str = ""

    @property
    def peak(self) -> float:
        """Largest sloshing height [m]."""
        return float(np.nanmax(self.eta))

    @property
    def t_peak(self) -> float:
        """Time of the largest sloshing height [s]."""
        return float(self.t[int(np.nanargmax(self.eta))])


def _prepare(motion: ContainerMotion, extend: float) -> ContainerMotion:
    if not isinstance(motion, ContainerMotion):
        msg = (
            f"motion must be a ContainerMotion (see motion_from_ee, motion_from_arrays), "
            f"got {type(motion).__name__}"
        )
        raise ConfigError(msg)
    return (
        motion.extended(motion.t[-1] - motion.t[0] + extend) if extend > 0 else motion
    )


def _check_sampling(model: str, w_max: float, dt: float) -> None:
    if w_max * dt > MAX_OMEGA_DT:
        msg = (
            f"sampling too coarse for model {model}: dt = {dt:g} s gives omega*dt = "
            f"{w_max * dt:.3f} > {MAX_OMEGA_DT} for its fastest mode ({w_max:.2f} rad/s); "
            f"resample to dt <= {MAX_OMEGA_DT / w_max:.4g} s or use method='adaptive'"
        )
        raise LimitError(msg)


def _x0(x0: ArrayLike | None, n_states: int, rhs: str) -> NDArray[np.float64]:
    if x0 is None:
        x = np.zeros(n_states)
        if rhs == "pend_zy":
            x[0] = 1e-4  # off the singularity at theta = 0 (thesis 2.1.1)
        return x
    arr = np.asarray(x0, dtype=np.float64)
    if arr.shape != (n_states,) or not np.isfinite(arr).all():
        msg = f"Expected x0 with shape ({n_states},) and finite values, got {arr!r}"
        raise ConfigError(msg)
    return arr


def predict(
    motion: ContainerMotion,
    container: Container,
    model: str,
    *,
    options: PredictOptions | None = None,
    **overrides: Any,
) -> SloshResult:
    """Predict the sloshing height of one motion with one model.

    Parameters
    ----------
    motion : ContainerMotion
        Model inputs (:func:`motion_from_ee`, :func:`motion_from_ee_csv`,
        :func:`motion_from_arrays`).
    container : Container
        Container and liquid.
    model : str
        One of :data:`MODEL_NAMES`.
    options : PredictOptions, optional
        Integrator, height formula, rest, pivot, modes, initial state, errors.
    **overrides
        Fields of :class:`PredictOptions` by name (``method="adaptive"``,
        ``n_modes=8``, ``extend=1.0``, ...); they override those of ``options``.

    Returns
    -------
    SloshResult

    Raises
    ------
    ConfigError
        Unknown model or bad option value.
    TypeError
        A keyword that is not a field of :class:`PredictOptions`.
    LimitError
        Sampling too coarse for the fixed-step integrator.
    SimulationError
        The integration diverged (unless ``ignore_errors``).

    Examples
    --------
    >>> import numpy as np
    >>> from sloshlab.sloshing import Container, motion_from_arrays, predict
    >>> t = np.arange(0, 5, 0.002)
    >>> acc = np.zeros((t.size, 3)); acc[:, 0] = 0.5   # steady 0.5 m/s^2 along x
    >>> res = predict(motion_from_arrays(t, acc), Container(), "multimode", n_modes=8)
    >>> bool(res.eta.max() > 0)
    True
    """
    opts = _options("predict", options, overrides)
    return predict_batch([motion], [container], model, options=opts)[0]


#: Tilt below which a motion counts as upright for the tilt warnings [rad] (0.5 deg).
TILT_WARN = math.radians(0.5)
#: Right-hand sides that take no tilt input (the documented limit of P1/P2, L/NL 1/2, ...).
_TILT_BLIND = ("smd_schoen", "pend_yx_schoen", "pend_zy", "nmm")
#: Right-hand sides that take the container's orientation in full (a tilt about any,
#: turning, axis: the twist-free frame of :mod:`sloshlab.sloshing.motion`).
_TILT_GENERAL = ("multimode", "pend_6d")


def _warn_tilt(model: str, spec: _Spec, motions: Sequence[ContainerMotion]) -> None:
    """Say so when a model cannot represent the tilt of the motion it is given.

    * The Schoenflies models (P1, P2, PYX, PZY, L1, L2, NL1, NL2, Lk, NLk) ignore tilt:
      on a wrist-compensated motion they predict the uncompensated sloshing.
    * multimode and P6D take the orientation in full (two-axis tilt): no warning,
      unless a motion carries an orientation but no twist-free ``frame``.
    * The other tilting models take the tilt about one fixed horizontal axis
      (``motion.tilt_axis``, the axis at the largest tilt). A motion whose tilt axis
      turns (tilt compensation of a 2-D path) also tilts about the perpendicular axis;
      that part is dropped, so the tilting models disagree: the 2-D ones (Ltilt,
      NLtilt, Ptilt) keep the out-of-plane acceleration without its compensating tilt,
      the planar ones (PL, PNL, Ptilt_planar) drop both (issue 11 item 6,
      docs/notes/issue-11.md).
    """
    general = spec.rhs in _TILT_GENERAL
    tilt = max(float(np.max(np.abs(m.tilt))) for m in motions)
    if spec.rhs in _TILT_BLIND:
        if tilt > TILT_WARN:
            msg = (
                f"model {model} ignores the container tilt (its documented limit), but "
                f"the motion tilts by up to {math.degrees(tilt):.1f} deg; use multimode "
                "or P6D (any tilt), or Ltilt, NLtilt, Ptilt (a fixed tilt axis)"
            )
            warnings.warn(msg, UserWarning, stacklevel=4)
        return
    off = 0.0
    for m in motions:
        # multimode and P6D read the twist-free frame; a motion built without one
        # (orientation but no frame) falls back to the fixed tilt axis
        if m.orientation is not None and not (general and m.frame is not None):
            along = np.clip(m.orientation[:, :, 2] @ m.tilt_axis, -1.0, 1.0)
            off = max(off, float(np.max(np.abs(np.arcsin(along)))))
    if off > TILT_WARN:
        msg = (
            f"model {model}: the motion also tilts by up to {math.degrees(off):.1f} deg "
            "about the horizontal axis perpendicular to its tilt axis (a turning tilt "
            "axis, e.g. a compensated 2-D path); this model takes one fixed axis "
            "and drops that part, so its prediction is not reliable here: use "
            "multimode or P6D"
        )
        warnings.warn(msg, UserWarning, stacklevel=4)


def _world_direction(
    direction: NDArray[np.float64], motion: ContainerMotion
) -> NDArray[np.float64]:
    """Turn a frame model's crest azimuth into the world azimuth.

    multimode and P6D give the crest's angle ``phi`` in the twist-free frame
    ``[e1, e2, a]``, which after a turning tilt has turned about ``a`` against the
    model axes by the swept solid angle: ``phi + frame_azimuth`` is then not the world
    azimuth (off by 4.8-6.1 deg once upright again, review of issue 13). The crest's
    world direction is ``cos phi e1 + sin phi e2``.
    """
    if motion.frame is None:
        return direction
    phi = direction - motion.frame_azimuth
    e1, e2 = motion.frame[:, :, 0], motion.frame[:, :, 1]
    w = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    return np.asarray(np.arctan2(w[:, 1], w[:, 0]), dtype=np.float64)


def _broadcast(
    motions: ContainerMotion | Sequence[ContainerMotion],
    containers: Container | Sequence[Container],
) -> tuple[list[ContainerMotion], list[Container], int]:
    """Return the motions, the containers and the batch size they broadcast to."""
    ms = [motions] if isinstance(motions, ContainerMotion) else list(motions)
    cs = [containers] if isinstance(containers, Container) else list(containers)
    if not ms or not cs:
        msg = "predict_batch needs at least one motion and one container"
        raise ConfigError(msg)
    for c in cs:
        if not isinstance(c, Container):
            msg = f"containers must be Container objects, got {type(c).__name__}"
            raise ConfigError(msg)
    B = max(len(ms), len(cs))
    if len(ms) not in (1, B) or len(cs) not in (1, B):
        msg = f"cannot broadcast {len(ms)} motions with {len(cs)} containers"
        raise ConfigError(msg)
    return ms, cs, B


def _on_one_grid(ms: Sequence[ContainerMotion]) -> bool:
    """Whether every motion has the first one's time grid (one compiled batch)."""
    return all(
        m.n_steps == ms[0].n_steps
        and abs(m.dt - ms[0].dt) < 1e-12 * ms[0].dt
        and m.t[0] == ms[0].t[0]
        for m in ms
    )


def _member(items: Sequence[_T], b: int) -> _T:
    """Item ``b`` of a broadcast operand (length 1 or the batch size)."""
    return items[b if len(items) > 1 else 0]


def _integrate_rk4(
    model: str,
    mid: int,
    ms: Sequence[ContainerMotion],
    params: Sequence[tuple[NDArray[np.float64], float]],
    inputs: Sequence[NDArray[np.float64]],
    U_all: NDArray[np.float64] | None,
    x0: NDArray[np.float64],
    n_check: int,
    limit: float,
    B: int,
) -> tuple[list[NDArray[np.float64]], list[int], NDArray[np.float64] | None]:
    """Fixed-step RK4: the states and first bad sample of each member (compiled)."""
    from sloshlab.sloshing.integrate import rk4_batch

    for b in range(B):
        _check_sampling(model, _member(params, b)[1], _member(ms, b).dt)
    P = np.stack([p for p, _ in params])
    if U_all is not None:
        X_all, fail = rk4_batch(
            mid,
            ms[0].t[0],
            ms[0].dt,
            U_all,
            np.tile(x0, (B, 1)),
            P,
            n_check=n_check,
            limit=limit,
        )
        return list(X_all), [int(f) for f in fail], X_all
    states: list[NDArray[np.float64]] = []
    fails: list[int] = []
    for b in range(B):
        m = _member(ms, b)
        X, fail = rk4_batch(
            mid,
            m.t[0],
            m.dt,
            _member(inputs, b)[None],
            x0[None],
            _member(params, b)[0][None],
            n_check=n_check,
            limit=limit,
        )
        states.append(X[0])
        fails.append(int(fail[0]))
    return states, fails, None


def _integrate_adaptive(
    method: str,
    mid: int,
    ms: Sequence[ContainerMotion],
    params: Sequence[tuple[NDArray[np.float64], float]],
    inputs: Sequence[NDArray[np.float64]],
    x0: NDArray[np.float64],
    n_check: int,
    limit: float,
    B: int,
    rtol: float,
    atol: float,
) -> tuple[list[NDArray[np.float64]], list[int], list[str]]:
    """solve_ivp per member: the states, first bad sample and solver message."""
    from sloshlab.sloshing.integrate import solve_adaptive

    solver = "RK45" if method == "adaptive" else method
    states: list[NDArray[np.float64]] = []
    fails: list[int] = []
    messages: list[str] = []
    for b in range(B):
        m = _member(ms, b)
        try:
            X, ok, message = solve_adaptive(
                mid,
                m.t,
                _member(inputs, b),
                x0,
                _member(params, b)[0],
                method=solver,
                rtol=float(rtol),
                atol=float(atol),
            )
        except ValueError as err:
            msg = f"solve_ivp refused method {solver!r}: {err}"
            raise ConfigError(msg) from err
        bad = ~np.isfinite(X).all(axis=1) | (np.abs(X[:, :n_check]) > limit).any(axis=1)
        fails.append(int(np.argmax(bad)) if bad.any() else -1)
        if not ok and not bad.any():
            fails[-1] = 0
        states.append(X)
        messages.append(message if not ok else "")
    return states, fails, messages


def _state_names(spec: _Spec, n_states: int) -> tuple[str, ...]:
    names = _STATE_NAMES.get(spec.rhs)
    if names is None:
        n = n_states // 4
        names = tuple(f"q{i + 1}_{a}" for i in range(n) for a in "xy") + tuple(
            f"q{i + 1}_{a}_dot" for i in range(n) for a in "xy"
        )
    return names


def predict_batch(
    motions: ContainerMotion | Sequence[ContainerMotion],
    containers: Container | Sequence[Container],
    model: str,
    *,
    options: PredictOptions | None = None,
    **overrides: Any,
) -> list[SloshResult]:
    """Predict many motions and/or parameter sets with one model.

    ``motions`` and ``containers`` broadcast: one of them may have length 1 (or be a
    single object). Motions on the same time grid are integrated in one compiled,
    parallel loop. ``options`` and ``**overrides`` are those of :func:`predict`
    (:class:`PredictOptions`), the same for every member.

    Returns
    -------
    list of SloshResult
        One per broadcast member, in order.

    Raises
    ------
    ConfigError, TypeError, LimitError, SimulationError
        As :func:`predict`; also motions and containers that do not broadcast.
    """
    opts = _options("predict_batch", options, overrides)
    spec = _spec(model)
    ms, cs, B = _broadcast(motions, containers)
    ms = [_prepare(m, float(opts.extend)) for m in ms]
    _warn_tilt(model, spec, ms)
    method = str(
        DEFAULT_METHOD.get(model, "rk4") if opts.method is None else opts.method
    )
    height = str(spec.height if opts.height is None else opts.height)
    params = [
        _params(
            spec,
            c,
            centre_height=opts.centre_height,
            n_modes=opts.n_modes,
            pivot=opts.pivot,
            linear=opts.linear,
            dx=opts.dx,
        )
        for c in cs
    ]
    n_states = _n_states(spec, params[0][0])
    if any(_n_states(spec, p) != n_states for p, _ in params):
        msg = "all containers of a batch must give the same number of model states"
        raise ConfigError(msg)
    U_all: NDArray[np.float64] | None = None
    if _on_one_grid(ms):
        from sloshlab.sloshing.integrate import N_INPUTS, fill_inputs

        U_all = np.empty((len(ms), ms[0].n_steps, N_INPUTS))
        for i, m in enumerate(ms):
            fill_inputs(m, U_all[i])
        inputs = list(U_all)
    else:
        inputs = [m.model_inputs() for m in ms]
    from sloshlab.sloshing.integrate import MODEL_IDS

    mid = MODEL_IDS[spec.rhs]
    x_start = _x0(opts.x0, n_states, spec.rhs)
    n_check, limit = _limits(spec, cs[0], params[0][0])
    X_all: NDArray[np.float64] | None = None
    if method == "rk4":
        states, fails, X_all = _integrate_rk4(
            model, mid, ms, params, inputs, U_all, x_start, n_check, limit, B
        )
        messages = ["" for _ in range(B)]
    else:
        states, fails, messages = _integrate_adaptive(
            method,
            mid,
            ms,
            params,
            inputs,
            x_start,
            n_check,
            limit,
            B,
            opts.rtol,
            opts.atol,
        )
    names = _state_names(spec, n_states)
    oks: list[bool] = []
    msgs: list[str] = []
    for b in range(B):
        m = _member(ms, b)
        k = fails[b]
        msg = messages[b]
        if k >= 0:
            where = f"at sample {k} (t = {m.t[k]:.4f} s)"
            msg = msg or (
                f"model {model} diverged {where}: a state became non-finite or left its "
                f"range (|displacement| > {DISPLACEMENT_LIMIT} R or |angle| > "
                f"{ANGLE_LIMIT} rad); the motion is outside the model's validity"
            )
            if not opts.ignore_errors:
                raise SimulationError(msg)
            states[b][k:] = np.nan
        oks.append(k < 0)
        msgs.append("" if k < 0 else msg)
    vectorised = X_all is not None and U_all is not None and len(cs) == 1
    if vectorised:
        assert X_all is not None and U_all is not None
        azimuth = np.array([m.frame_azimuth for m in ms])[:, None]
        with np.errstate(invalid="ignore"):
            eta_all, dir_all, extra_all = _outputs(
                spec, cs[0], params[0][0], X_all, U_all, azimuth, height
            )
    results: list[SloshResult] = []
    for b in range(B):
        m = _member(ms, b)
        if vectorised:
            ib = b if eta_all.shape[0] > 1 else 0
            eta, direction = eta_all[ib], dir_all[ib]
            extra = {key: v[b if v.shape[0] > 1 else 0] for key, v in extra_all.items()}
        else:
            with np.errstate(invalid="ignore"):
                eta, direction, extra = _outputs(
                    spec,
                    _member(cs, b),
                    _member(params, b)[0],
                    states[b],
                    _member(inputs, b),
                    m.frame_azimuth,
                    height,
                )
        if spec.rhs in _TILT_GENERAL:
            direction = _world_direction(direction, m)
        results.append(
            SloshResult(
                t=m.t,
                eta=eta,
                direction=direction,
                states=states[b],
                state_names=names,
                model=model,
                extra=extra,
                success=oks[b],
                message=msgs[b],
            )
        )
    return results
