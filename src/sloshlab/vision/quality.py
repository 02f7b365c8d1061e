"""Per-frame quality of a sloshing-height series: uncertainty and outlier tests.

Two physical facts bound how a real free surface can move between frames:

* its motion is dominated by the first antisymmetric sloshing mode of the cylinder,
  ``omega_11^2 = g xi_11 / R tanh(xi_11 h / R)`` with ``xi_11 = 1.8412`` (the first zero
  of ``J1'``), plus the weaker second radial mode ``xi_12 = 5.3314``;
* its height cannot exceed a maximum amplitude ``A``.

So a sample's deviation from the mean of its two neighbours (a discrete second
difference) cannot exceed ``a_max dt^2 / 2`` with ``a_max = A (omega_11^2 + w_2 omega_12^2)``
(``w_2`` the weight of the second mode), plus the measurement noise. A frame above that
bound, and larger than its neighbours' deviations (a single-frame spike makes its
neighbours deviate by half as much, opposite), is an outlier. The bound for R = 49 mm,
h = 78 mm, A = 20 mm at 60 fps with 0.1 mm noise is 2.8 mm: a 3 mm single-frame jump
is found.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError

__all__ = [
    "XI_11",
    "XI_12",
    "SpikeBound",
    "find_spikes",
    "mode_omegas",
    "plane_eta_uncertainty",
    "spike_bound",
]

#: First zero of J1' (first antisymmetric mode of a cylinder).
XI_11 = 1.8411837813
#: Second zero of J1' (second radial antisymmetric mode).
XI_12 = 5.3314427735
_G = 9.80665


def mode_omegas(
    radius: float, fill_height: float, g: float = _G
) -> tuple[float, float]:
    """Angular frequencies of the first two antisymmetric modes of a cylinder [rad/s].

    Parameters
    ----------
    radius, fill_height : float
        Container radius and liquid depth [m].
    g : float
        Gravity [m/s^2].

    Examples
    --------
    >>> w1, w2 = mode_omegas(0.049, 0.078)
    >>> round(w1 / (2 * np.pi), 2)
    3.05
    """
    if not (
        radius > 0
        and fill_height > 0
        and np.isfinite(radius)
        and np.isfinite(fill_height)
    ):
        msg = (
            f"radius and fill height must be positive, got {radius!r}, {fill_height!r}"
        )
        raise ConfigError(msg)
    w = [
        float(np.sqrt(g * xi / radius * np.tanh(xi * fill_height / radius)))
        for xi in (XI_11, XI_12)
    ]
    return w[0], w[1]


@dataclass(frozen=True)
class SpikeBound:
    """The largest second difference a surface can show, and what it came from.

    Attributes
    ----------
    bound : float
        Largest allowed ``|eta_i - (eta_{i-1} + eta_{i+1}) / 2|`` [m].
    amplitude : float
        Maximum amplitude used [m].
    omega : (float, float)
        The two mode frequencies [rad/s].
    noise : float
        Per-sample noise used [m].
    dt : float
        Sample period [s].
    """

    bound: float
    amplitude: float
    omega: tuple[float, float]
    noise: float
    dt: float


def spike_bound(
    radius: float,
    fill_height: float,
    dt: float,
    amplitude: float,
    noise: float,
    *,
    second_mode_weight: float = 0.1,
    safety: float = 1.5,
) -> SpikeBound:
    """Bound of the second difference of a physical surface height.

    ``bound = safety * A (w1^2 + w_2 w2^2) dt^2 / 2 + 6 sqrt(35/18) noise``: the first
    term is the largest second difference of the surface (how far it can bend away
    between frames), a conservative allowance for the measurement's own error in
    motion; the second is six standard deviations of white noise through the cubic
    stencil of :func:`find_spikes` (``sqrt(1 + 34/36)``). ``safety`` covers the crest
    sharpening of nonlinear sloshing.

    Parameters
    ----------
    radius, fill_height : float
        Container radius and liquid depth [m].
    dt : float
        Sample period [s].
    amplitude : float
        Maximum sloshing height [m].
    noise : float
        Standard deviation of a sample's noise [m] (e.g. from the rest frames).
    second_mode_weight : float
        Amplitude of the second mode relative to ``amplitude``: 0.1, about the ratio of
        the modal participation factors ``1 / (xi_1n^2 - 1)`` of the two modes under
        lateral excitation (0.087).
    safety : float
        Factor on the kinematic part.
    """
    if not (dt > 0 and np.isfinite(dt)):
        msg = f"sample period must be positive, got {dt!r}"
        raise ConfigError(msg)
    if not (amplitude >= 0 and noise >= 0):
        msg = f"amplitude and noise must be >= 0, got {amplitude!r}, {noise!r}"
        raise ConfigError(msg)
    w1, w2 = mode_omegas(radius, fill_height)
    acc = amplitude * (w1**2 + second_mode_weight * w2**2)
    bound = safety * 0.5 * acc * dt**2 + 6.0 * np.sqrt(35.0 / 18.0) * noise
    return SpikeBound(float(bound), float(amplitude), (w1, w2), float(noise), float(dt))


def find_spikes(
    eta: npt.ArrayLike, bound: float, *, max_rounds: int = 3
) -> NDArray[np.bool_]:
    """Return samples that deviate from their neighbours' smooth path by more than ``bound``.

    Each sample is compared with the cubic through its four neighbours,
    ``(-eta[i-2] + 4 eta[i-1] + 4 eta[i+1] - eta[i+2]) / 6``: on a physical surface that
    prediction is within ``A omega^4 dt^4 / 6`` (about 0.1 mm at 20 mm, 3 Hz, 60 fps), far
    inside ``bound``, so the natural curvature does not mask or fake a spike. A jump ``s``
    in one sample gives ``s`` there and ``-2 s / 3`` at both neighbours; a sample is
    flagged when its deviation exceeds ``bound``, is the largest among its neighbours and
    has that shape (a step between two samples, -s/2 and +s/2 beside +s/6 and -s/6, is
    not a one-frame outlier and is not flagged). A
    flagged sample is set aside and the test repeated. Samples without four finite
    neighbours (the first and last two, next to NaN) are not tested.

    Parameters
    ----------
    eta : array-like, shape (n,)
        Heights on a regular clock [m].
    bound : float
        :attr:`SpikeBound.bound` [m].

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    e = np.array(eta, dtype=np.float64)
    out = np.zeros(e.size, bool)
    if e.size < 5:
        return out
    for _ in range(max_rounds):
        x = np.where(out, np.nan, e)
        d = np.full(e.size, np.nan)
        d[2:-2] = x[2:-2] - (-x[:-4] + 4.0 * x[1:-3] + 4.0 * x[3:-1] - x[4:]) / 6.0
        d0 = np.nan_to_num(d, nan=0.0)
        a = np.abs(d0)
        left, right = np.r_[0.0, d0[:-1]], np.r_[d0[1:], 0.0]
        a_nb = np.maximum(np.abs(left), np.abs(right))
        # the shape of a one-sample jump: both neighbours deviate the other way, by
        # similar amounts (2/3 each); a step between two samples gives 1/6 and 1/2
        with np.errstate(invalid="ignore", divide="ignore"):
            shape = (
                (left * d0 < 0)
                & (right * d0 < 0)
                & (np.abs(left) <= 2.0 * np.abs(right))
                & (np.abs(right) <= 2.0 * np.abs(left))
            )
        new = (a > bound) & (a >= 0.5 * a_nb) & shape & ~out
        if not new.any():
            break
        out |= new
    return out


def plane_eta_uncertainty(
    coef: npt.ArrayLike,
    cov: npt.ArrayLike,
    rest: npt.ArrayLike,
    radius: float,
    *,
    level: Literal["rest", "fit"] = "fit",
) -> NDArray[np.float64]:
    """Return the standard uncertainty of the height from a plane fit.

    The height is ``eta = (c - c0) + R |(a - a0, b - b0)|`` (``level="fit"``) or
    ``R |(a - a0, b - b0)|`` (``level="rest"``), as in
    :func:`~sloshlab.vision.surface.peak_from_planes`. First-order propagation of the
    per-frame coefficient covariance (the rest plane is a median over many frames and its
    uncertainty is neglected).

    Parameters
    ----------
    coef : array-like, shape (n, 3)
        ``(c, a, b)`` per frame.
    cov : array-like, shape (n, 3, 3)
        Their covariance [m^2, m, -].
    rest : array-like, shape (3,)
        Rest plane.
    radius : float
        Container radius [m].
    level : {"fit", "rest"}
        Which level the height takes (see above).

    Returns
    -------
    ndarray, shape (n,)
        [m]; NaN where the fit is NaN.
    """
    cf = np.asarray(coef, dtype=np.float64)
    C = np.asarray(cov, dtype=np.float64)
    g = cf[:, 1:] - np.asarray(rest, dtype=np.float64)[1:]
    mag = np.hypot(g[:, 0], g[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        dirn = np.where(mag[:, None] > 1e-12, g / mag[:, None], 0.0)
    dc = 1.0 if level == "fit" else 0.0
    J = np.concatenate([np.full((cf.shape[0], 1), dc), radius * dirn], axis=1)
    var = np.einsum("ni,nij,nj->n", J, C, J)
    # a flat surface: the direction of the tilt is unknown, use the trace of the slopes
    flat = mag <= 1e-12
    var[flat] = dc * C[flat, 0, 0] + radius**2 * (C[flat, 1, 1] + C[flat, 2, 2])
    return np.asarray(np.sqrt(np.maximum(var, 0.0)), dtype=np.float64)
