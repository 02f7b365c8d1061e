"""Sloshing-like test signals for the analysis tests, built independently here.

The "model" series is a damped linear oscillator (the first sloshing mode of the lab's
cup, omega = 19.15 rad/s, zeta = 0.005; sloshing_models.md §2.3) driven by a cycloidal
0.5 m translation, integrated with scipy; it only serves as a realistic signal shape.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lsim

from sloshlab.analysis import Series

OMEGA = 19.15  # rad/s, first mode of R = 49 mm, h = 80 mm (sloshing_models.md §2.3)
ZETA = 0.005


def oscillator_series(
    *,
    duration: float = 2.0,
    idle: float = 1.0,
    rest: float = 5.0,
    peak: float = 0.02,
    fs: float = 500.0,
    name: str = "L2",
) -> Series:
    """|eta| of a mode driven by a cycloidal 0.5 m move after ``idle`` seconds."""
    t = np.arange(0.0, idle + duration + rest, 1.0 / fs)
    u = np.clip((t - idle) / duration, 0.0, 1.0)
    acc = np.where(
        (u > 0) & (u < 1), 0.5 * 2 * np.pi / duration**2 * np.sin(2 * np.pi * u), 0
    )
    _, x, _ = lsim(([-1.0], [1.0, 2 * ZETA * OMEGA, OMEGA**2]), acc, t)
    eta = np.abs(x)
    return Series(t, eta * peak / eta.max(), name)


def camera_copy(
    model: Series,
    shift: float,
    rng: np.random.Generator,
    *,
    fps: float = 60.0,
    noise: float = 0.5e-3,
    duration: float = 20.0,
) -> Series:
    """The model seen by a camera: resampled at ``fps``, shifted, noisy, |.|-ed."""
    t = np.arange(0.0, duration, 1.0 / fps)
    clean = np.interp(t - shift, model.t, model.eta, left=0.0, right=model.eta[-1])
    return Series(t, np.abs(clean + rng.normal(0.0, noise, t.size)), "measured")
