"""Sloshing models for an upright cylindrical container moved by a robot.

Public API (stable contract; SI units, time-first arrays)
---------------------------------------------------------
``Container(radius=0.049, fill_height=0.08, *, n_modes=3, ...)``
    Frozen dataclass of the liquid/container (water defaults; the lab's cup is
    R = 0.049 m, h = 0.08 m). ``container.mode(n)`` -> :class:`ModeParameters` with
    ``omega, length, mass, stiffness, damping_coeff, zeta, gamma_l, gamma_nl, k_pend,
    h_mass, hinge`` for mode n = 1, 2, ...; ``container.modes`` is the tuple of all.
``MODEL_NAMES``
    ``("P1", "P2", "L1", "L2", "NL1", "NL2", "Ltilt", "NLtilt", "Ptilt", "P6D", "multimode",
    "Lk", "NLk", "PL", "PNL", "Ptilt_planar", "PZY", "PYX")``.
``ContainerMotion``
    Model inputs on a uniform time grid: ``t (N,)`` [s], ``acc (N, 3)`` acceleration of
    the container reference point (bottom centre) in world axes [m/s^2] (gravity not
    included), ``yaw, yaw_rate, yaw_acc (N,)`` container yaw about world z, ``tilt,
    tilt_rate, tilt_acc (N,)`` tilt about the horizontal ``tilt_axis (3,)``,
    ``orientation (N, 3, 3)`` container-to-world rotation, and the twist-free container
    frame ``frame (N, 3, 3)`` with its angular velocity and acceleration about its two
    horizontal axes ``frame_rate, frame_acc (N, 2)`` (what multimode and P6D read).
``motion_from_ee(t, tcp2world, *, bottom_offset=0.0, tilt_axis=None) -> ContainerMotion``
    From sampled TCP poses ``(N, 4, 4)`` in the world frame (z up), by smooth
    differentiation of the sampled poses.
``motion_from_ee_csv(path, *, robot="smartsix", q0=LAB_Q0_2024, tool_offset=0.08)``
    Reads a lab EE CSV (pose relative to the start pose) and puts it in the world
    (robot base) frame with the forward kinematics of ``q0``.
``motion_from_arrays(t, acc, *, yaw=..., tilt=..., ...)``
    From exact derivatives provided by a generator.
``predict(motion, container, model, *, method="rk4", ...) -> SloshResult``
    ``result.t (N,)`` [s], ``result.eta (N,)`` [m] sloshing height at the wall,
    ``result.direction (N,)`` [rad] world azimuth of the highest wall point (NaN where
    undefined), ``result.states (N, n_states)``, ``result.state_names``,
    ``result.model``.
``predict_batch(motions, containers, model, ...) -> list[SloshResult]``
    Many motions and/or parameter sets at once (one compiled loop, batched).

Models are documented right-hand sides in :mod:`sloshlab.sloshing.models` (one file
per family) with state tables; equations follow the corrected forms of
``shared/reference/sloshing_models.md`` §2-5.
"""

from sloshlab.sloshing.container import (
    LAB_FILL_HEIGHT,
    LAB_RADIUS,
    Container,
    ModeParameters,
    bessel_roots,
)
from sloshlab.sloshing.identify import DecayFit, identify_decay
from sloshlab.sloshing.motion import (
    LAB_Q0_2024,
    ContainerMotion,
    motion_from_arrays,
    motion_from_ee,
    motion_from_ee_csv,
)
from sloshlab.sloshing.predict import (
    MODEL_NAMES,
    PredictOptions,
    SloshResult,
    predict,
    predict_batch,
)

__all__ = [
    "LAB_FILL_HEIGHT",
    "LAB_Q0_2024",
    "LAB_RADIUS",
    "MODEL_NAMES",
    "Container",
    "ContainerMotion",
    "DecayFit",
    "ModeParameters",
    "PredictOptions",
    "SloshResult",
    "bessel_roots",
    "identify_decay",
    "motion_from_arrays",
    "motion_from_ee",
    "motion_from_ee_csv",
    "predict",
    "predict_batch",
]
