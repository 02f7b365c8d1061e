"""The virtual liquid of the ``sim`` backend: a free surface following a prediction.

The film stage renders both support cameras over a liquid whose free-surface slopes
follow a model prediction (the multi-mode potential-flow reference) in the container
frame, so the vision chain is measured against a known surface.

The cameras ride on the container's support (thesis §3.1.3), so the film is rendered in
the container frame: a tilted container looks upright to them, and its liquid shows the
tilt as a surface slope. :func:`container_azimuth` turns a prediction's direction into
that frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.vision.synthetic import SurfaceMotion

if TYPE_CHECKING:
    from sloshlab.sloshing.motion import ContainerMotion

__all__ = ["PredictedSurface", "container_azimuth"]


def container_azimuth(
    direction: NDArray[np.float64],
    motion: ContainerMotion,
    tcp2world: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Direction of the highest wall point in the container (TCP) frame.

    ``SloshResult.direction`` is the world azimuth of the crest's direction from the
    container axis (projected on the world x-y plane when the container is tilted). The
    crest's vector ``w`` is the unit vector perpendicular to the axis ``a`` whose
    projection has that azimuth: ``w ~ (cos d, sin d, -(a_x cos d + a_y sin d)/a_z)``.
    Here it is expressed in the TCP's own ``x, y`` axes. Subtracting the TCP's yaw
    instead is exact only upright: with a tilt whose axis turns, the TCP turns about
    ``a`` against the world azimuth (4.7 deg on the lab's arc tilted by 11 deg).

    Parameters
    ----------
    direction : ndarray, shape (n,)
        ``SloshResult.direction`` on ``motion`` [rad] (NaN at rest).
    motion : ContainerMotion
        The motion it was predicted from (its sample count is checked).
    tcp2world : ndarray, shape (n, 4, 4)
        The container (TCP) poses of ``motion``; their z axis is the container axis.

    Returns
    -------
    ndarray, shape (n,)
        Azimuth about the container axis from the TCP's x axis [rad], in
        ``(-pi, pi]``; NaN where ``direction`` is NaN.

    Raises
    ------
    ConfigError
        The shapes disagree, or a container axis is not above the horizontal.
    """
    d = np.asarray(direction, dtype=np.float64)
    T = np.asarray(tcp2world, dtype=np.float64)
    n = motion.n_steps
    if d.shape != (n,) or T.shape != (n, 4, 4):
        msg = (
            f"container_azimuth: direction {d.shape} and tcp2world {T.shape} must be "
            f"({n},) and ({n}, 4, 4), the motion's {n} samples"
        )
        raise ConfigError(msg)
    a = T[:, :3, 2]
    if np.any(a[:, 2] <= 1e-6):
        k = int(np.argmax(a[:, 2] <= 1e-6))
        msg = (
            f"container_azimuth: the container axis at sample {k} is not above the "
            f"horizontal (a_z = {a[k, 2]:.3g}); the crest's world azimuth does not "
            "define its direction there"
        )
        raise ConfigError(msg)
    c, s_ = np.cos(d), np.sin(d)
    w = np.stack([c, s_, -(a[:, 0] * c + a[:, 1] * s_) / a[:, 2]], axis=1)
    az = np.arctan2(
        np.einsum("ni,ni->n", w, T[:, :3, 1]), np.einsum("ni,ni->n", w, T[:, :3, 0])
    )
    return np.asarray(az, dtype=np.float64)


@dataclass(frozen=True)
class _SurfaceTable:
    t: NDArray[np.float64]
    slopes: NDArray[np.float64]


@dataclass(frozen=True)
class PredictedSurface(SurfaceMotion):
    """A free surface whose slopes follow a model prediction (container frame)."""

    table: _SurfaceTable | None = None

    @classmethod
    def from_prediction(
        cls,
        t: NDArray[np.float64],
        eta: NDArray[np.float64],
        azimuth: NDArray[np.float64],
        radius: float,
    ) -> PredictedSurface:
        """Slopes ``eta / R`` along ``azimuth`` [rad] at times ``t`` [s].

        Parameters
        ----------
        t : ndarray, shape (n,)
            Time [s].
        eta : ndarray, shape (n,)
            Peak sloshing height [m].
        azimuth : ndarray, shape (n,)
            Direction of the peak in the container frame [rad] (NaN at rest).
        radius : float
            Container radius [m].
        """
        az = np.where(np.isfinite(azimuth), azimuth, 0.0)
        s = np.column_stack([np.cos(az), np.sin(az)]) * (eta / radius)[:, None]
        amp = (float(np.abs(s[:, 0]).max()), float(np.abs(s[:, 1]).max()))
        return cls(t_start=1.0, amplitude=amp, table=_SurfaceTable(t, s))

    def slopes(self, t: Any) -> NDArray[np.float64]:
        """Surface slopes ``(a, b)``, shape (n, 2), at times ``t`` [s]."""
        assert self.table is not None
        tt = np.asarray(t, dtype=np.float64)
        a = np.interp(tt, self.table.t, self.table.slopes[:, 0])
        b = np.interp(tt, self.table.t, self.table.slopes[:, 1])
        return np.stack([a, b], axis=-1)
