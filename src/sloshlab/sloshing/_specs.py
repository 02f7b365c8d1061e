"""The model table: each model's right-hand side, states, height and parameters.

What :func:`sloshlab.sloshing.predict` needs to know of a model by name (the names
and their meaning are in :mod:`sloshlab.sloshing.predict`): the compiled right-hand
side it integrates, its state layout, the default height formula, the parameter
vector built from a :class:`~sloshlab.sloshing.container.Container`, and the limits
beyond which an integration counts as diverged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.sloshing.container import Container

__all__ = [
    "ANGLE_LIMIT",
    "DEFAULT_METHOD",
    "DISPLACEMENT_LIMIT",
    "EXPERIMENTAL_MODEL_NAMES",
    "MAX_OMEGA_DT",
    "MODEL_NAMES",
]

#: Largest admissible ``omega * dt`` of the fixed-step RK4 (>= 12.6 samples a period).
MAX_OMEGA_DT = 0.5
#: Largest pendulum angle before the integration counts as diverged [rad].
ANGLE_LIMIT = 1.5
#: Largest sloshing-mass displacement before it counts as diverged, in radii.
DISPLACEMENT_LIMIT = 10.0


@dataclass(frozen=True, slots=True)
class _Spec:
    rhs: str
    n_states: int
    nonlinear: bool
    yaw_mode: int = 0
    height: str = "gamma_l"
    parabola: bool = False
    pivot: str = "none"  # none | geometric (tilt models)


_SPECS: dict[str, _Spec] = {
    "P1": _Spec("pend_yx_schoen", 6, True, 1, "tan"),
    "P2": _Spec("pend_yx_schoen", 6, True, 2, "tan"),
    "L1": _Spec("smd_schoen", 6, False, 0, "gamma_l", True),
    "L2": _Spec("smd_schoen", 6, False, 0, "gamma_l"),
    "NL1": _Spec("smd_schoen", 6, True, 0, "gamma_nl", True),
    "NL2": _Spec("smd_schoen", 6, True, 0, "gamma_nl"),
    "Ltilt": _Spec("smd_tilt", 4, False, 0, "gamma_l", pivot="geometric"),
    "NLtilt": _Spec("smd_tilt", 4, True, 0, "gamma_nl", pivot="geometric"),
    "Ptilt": _Spec("pend_yx_tilt", 4, True, 0, "tan", pivot="geometric"),
    "P6D": _Spec("pend_6d", 4, True, 0, "tan", pivot="geometric"),
    "multimode": _Spec("multimode", 0, False, 0, "wall", pivot="geometric"),
    "Lk": _Spec("smd_schoen", 6, False, 1, "gamma_l"),
    "NLk": _Spec("smd_schoen", 6, True, 1, "gamma_nl"),
    "PL": _Spec("pend_planar", 2, False, 0, "tan"),
    "PNL": _Spec("pend_planar", 2, True, 0, "tan"),
    "Ptilt_planar": _Spec("pend_planar", 2, True, 0, "tan", pivot="geometric"),
    "PYX": _Spec("pend_yx_schoen", 6, True, 0, "tan"),
    "PZY": _Spec("pend_zy", 4, True, 0, "tan"),
    "NMM": _Spec("nmm", 10, True, 0, "wall"),
}

#: Integrator used when ``method`` is not given. The first (Z-Y) parametrisation of the
#: spherical pendulum is singular at rest (the azimuth is undefined at theta = 0), which a
#: fixed-step RK4 on the trajectory's sampling does not cross reliably (it diverged on 4
#: of the 18 lab motions); the adaptive solver does, and then agrees with PYX.
DEFAULT_METHOD: dict[str, str] = {"PZY": "adaptive"}

#: Experimental models: accepted by :func:`predict` by name, but not in
#: :data:`MODEL_NAMES` (so not in ``--model all`` nor ``sloshlab validate``'s default).
#: NMM costs ~50 us a right-hand side (a 72-point surface quadrature), ~800x the
#: others, and did not close the RotDec gap it was built for (docs/notes/issue-11.md, H9).
EXPERIMENTAL_MODEL_NAMES: tuple[str, ...] = ("NMM",)

#: Names of the established models (thesis names first); see also
#: :data:`EXPERIMENTAL_MODEL_NAMES`.
MODEL_NAMES: tuple[str, ...] = tuple(
    k for k in _SPECS if k not in EXPERIMENTAL_MODEL_NAMES
)

_STATE_NAMES = {
    "smd_schoen": ("x", "y", "x_dot", "y_dot", "theta_l", "theta_l_dot"),
    "smd_tilt": ("x", "y", "x_dot", "y_dot"),
    "pend_yx_schoen": (
        "phi_y",
        "phi_x",
        "phi_y_dot",
        "phi_x_dot",
        "theta_l",
        "theta_l_dot",
    ),
    "pend_yx_tilt": ("phi_y", "phi_x", "phi_y_dot", "phi_x_dot"),
    "pend_6d": ("phi_y", "phi_x", "phi_y_dot", "phi_x_dot"),
    "pend_planar": ("theta", "theta_dot"),
    "pend_zy": ("theta", "phi", "theta_dot", "phi_dot"),
    "nmm": tuple(f"beta_{m}" for m in ("11c", "11s", "01", "21c", "21s"))
    + tuple(f"R_{m}" for m in ("11c", "11s", "01", "21c", "21s")),
}


def _spec(model: str) -> _Spec:
    try:
        return _SPECS[model]
    except KeyError:
        names = ", ".join(MODEL_NAMES + EXPERIMENTAL_MODEL_NAMES)
        msg = f"unknown sloshing model {model!r}; choose one of: {names}"
        raise ConfigError(msg) from None


def _params(
    spec: _Spec,
    c: Container,
    *,
    centre_height: float = 0.0,
    n_modes: int | None = None,
    pivot: str = "geometric",
    linear: bool | None = None,
    dx: float = 0.0,
) -> tuple[NDArray[np.float64], float]:
    """Parameter vector and the largest model frequency [rad/s]."""
    centre = float(centre_height)
    if spec.rhs == "nmm":
        from sloshlab.sloshing.models.nonlinear_modal import mode_omegas, nmm_params

        if c.omega is not None:
            msg = (
                f"model NMM takes its frequencies from the geometry (R, h, g); "
                f"Container.omega = {c.omega} cannot be applied to it (leave it None)"
            )
            raise ConfigError(msg)
        p = nmm_params(c.radius, c.fill_height, c.g, c.mode(1).zeta)
        return p, float(mode_omegas(c.radius, c.fill_height, c.g).max())
    if spec.rhs == "multimode":
        n_modes = int(c.n_modes if n_modes is None else n_modes)
        if n_modes > c.n_modes:
            from dataclasses import replace

            c = replace(c, n_modes=n_modes)
        modes = c.modes[:n_modes]
        p = np.zeros(2 + 4 * n_modes)
        p[0] = n_modes
        p[1] = c.g
        for i, m in enumerate(modes):
            p[2 + 4 * i : 6 + 4 * i] = (
                m.omega,
                m.zeta,
                m.mass_height - centre,
                m.gamma_nl,
            )
        return p, max(m.omega for m in modes)
    if spec.rhs == "pend_6d" and linear:
        msg = "model P6D has no linear form (linear=True); use multimode or Ltilt"
        raise ConfigError(msg)
    m = c.mode(1)
    p = np.zeros(12)
    p[0] = m.omega
    p[1] = m.zeta
    p[2] = c.g
    p[3] = m.length
    p[4] = c.alpha / c.radius ** (2.0 * c.w - 2.0) if c.alpha_normalised else c.alpha
    p[5] = c.w
    # ``pivot`` is checked by PredictOptions, the one way in.
    if spec.pivot == "geometric" and pivot == "geometric":
        p[6] = (m.mass_height if spec.rhs == "smd_tilt" else m.pivot_height) - centre
    elif spec.rhs == "smd_tilt":
        p[6] = 0.0
    p[7] = c.drag_value / c.inertia
    p[8] = spec.yaw_mode
    nonlinear = spec.nonlinear if linear is None else not bool(linear)
    p[9] = 1.0 if nonlinear else 0.0
    p[10] = float(dx)
    w_max = m.omega
    if spec.yaw_mode == 1:
        w_max = max(w_max, 0.5 * p[7])
    return p, w_max


def _n_states(spec: _Spec, p: NDArray[np.float64]) -> int:
    return 4 * int(p[0]) if spec.rhs == "multimode" else spec.n_states


def _limits(spec: _Spec, c: Container, p: NDArray[np.float64]) -> tuple[int, float]:
    if spec.rhs == "multimode":
        return 2 * int(p[0]), DISPLACEMENT_LIMIT * c.radius
    if spec.rhs.startswith("smd") or spec.rhs == "nmm":
        return (5 if spec.rhs == "nmm" else 2), DISPLACEMENT_LIMIT * c.radius
    return (1 if spec.rhs in ("pend_planar", "pend_zy") else 2), ANGLE_LIMIT
