"""Forward model of the liquid's visible upper edge: where a ray's path in the liquid ends.

The segmenter (:class:`~sloshlab.vision.segment.LiquidSegmenter` with a *profile* edge)
places the sub-pixel edge of each image column where a sharp step would hold the same
amount of backdrop as the observed colour profile. For dyed liquid that absorbs light
(Beer-Lambert) that step is not at the contact line: the ray through the contact line has
no path in the liquid and shows the backdrop, and a ray a little lower shows the liquid in
proportion to its path ``L``. With ``f(L)`` the liquid fraction of a ray's colour, the
step sits where the ray's path in the liquid is ``tau = integral (1 - f(L)) dL`` (a mean
free path), whatever the ray's angle or the surface's slope.

So the surface is fitted to the points at path ``tau`` inside the liquid along each edge
ray, from the wall point where the ray's chord through the cylinder is below the surface
(:func:`edge_points`). For a plane, the modelled path of every edge ray is then ``tau``:
the plane through those points is the plane whose modelled optical depth at the observed
edges is the edge's. The wall back-projection (``tau = 0``) reads a wall seen at a
depression ``theta``, where the surface rises towards the wall with slope ``s``, too low
by about ``tau (sin theta + s cos theta)``, which under-estimates the peak by a few %.

``tau`` depends on the dye, the light and the image chain, so it is measured on each
video (:func:`calibrate_depth`): it is the depth at which the two cameras, which see
different parts of the wall, agree best in motion.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.vision.surface import edge_points, fit_planes, peak_from_planes

__all__ = [
    "DepthCalibration",
    "calibrate_depth",
    "edge_points",
]

log = logging.getLogger(__name__)

#: Edge depths tried by :func:`calibrate_depth` [m].
DEPTH_CANDIDATES = (0.0, 0.75e-3, 1.5e-3, 2.25e-3, 3e-3, 4e-3, 5e-3)


@dataclass(frozen=True)
class DepthCalibration:
    """The edge depth ``tau`` chosen by :func:`calibrate_depth`, and how.

    Attributes
    ----------
    depth : float
        ``tau`` [m].
    candidates : ndarray, shape (k,)
        The depths tried [m].
    disagreement : ndarray, shape (k,)
        RMS difference of the two single-camera heights at each candidate [m].
    n_frames : int
        Moving frames used (0: none moved enough, ``depth`` is the fallback).
    """

    depth: float
    candidates: NDArray[np.float64]
    disagreement: NDArray[np.float64]
    n_frames: int


def calibrate_depth(
    cams: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    radius: float,
    init: npt.ArrayLike,
    n_rest: int,
    *,
    candidates: npt.ArrayLike = DEPTH_CANDIDATES,
    min_height: float = 2e-3,
    max_frames: int = 60,
    fallback: float = 0.0,
    shape: Literal["plane", "bessel"] = "plane",
    edge_rule: Literal["point", "ray_mean"] = "point",
) -> DepthCalibration:
    """Choose the edge depth ``tau`` that makes the two cameras agree in motion.

    At rest the depth is not observable with cameras at one height: it moves every edge
    point of a camera by about the same height, which the rest level absorbs. In motion it
    is: the error of the wall back-projection grows with the surface's slope towards the
    wall each camera sees, and the two cameras see different parts of the wall. So each
    candidate depth fits each camera alone (started from the joint fit), and the depth
    whose two sloshing heights differ least (RMS over the moving frames, refined by a
    parabola through the best three candidates) is chosen.

    Parameters
    ----------
    cams : list of (origin, dirs)
        The two cameras' centres, shape (3,), and edge-ray directions, shape
        (n_frames, n_cols, 3), as for :func:`~sloshlab.vision.surface.fit_planes`.
    radius : float
        Container radius [m].
    init : array-like, shape (3,)
        Initial plane ``(c, a, b)``.
    n_rest : int
        The first ``n_rest`` frames are at rest (the reference of the heights).
    candidates : array-like, shape (k,)
        Depths to try [m], increasing.
    min_height : float
        Frames whose joint height at zero depth is below this are not used [m].
    max_frames : int
        At most this many moving frames are used (the highest), for speed.
    fallback : float
        Depth returned when fewer than 10 frames move [m].
    shape : {"plane", "bessel"}
        Surface shape of the fits (:func:`~sloshlab.vision.surface.fit_planes`).
    edge_rule : {"point", "ray_mean"}
        Edge rule of the fits (:func:`~sloshlab.vision.surface.fit_planes`).

    Returns
    -------
    DepthCalibration
    """
    cand = np.asarray(candidates, dtype=np.float64)
    if len(cams) != 2:
        return DepthCalibration(fallback, cand, np.full(cand.size, np.nan), 0)
    init_a = np.asarray(init, dtype=np.float64)
    f0 = fit_planes(cams, radius, init=init_a, depth=[0.0, 0.0], shape=shape)
    with np.errstate(all="ignore"):
        r0 = np.nanmedian(f0.coef[:n_rest], axis=0)
    eta0 = peak_from_planes(f0.coef, r0, radius)[0]
    moving = np.flatnonzero(np.nan_to_num(eta0) > min_height)
    if moving.size < 10 or not np.all(np.isfinite(r0)):
        log.info("edge depth: only %d moving frames; tau = %g m", moving.size, fallback)
        return DepthCalibration(fallback, cand, np.full(cand.size, np.nan), 0)
    moving = moving[np.argsort(eta0[moving])[::-1][:max_frames]]
    pick = np.concatenate([np.arange(n_rest), np.sort(moving)])
    sub = [(o, d[pick]) for o, d in cams]
    start0 = np.where(np.isfinite(f0.coef[pick]), f0.coef[pick], init_a)
    dis = np.full(cand.size, np.nan)
    for k, tau in enumerate(cand):
        fj = fit_planes(
            sub,
            radius,
            init=start0,
            n_iter=3,
            depth=[tau, tau],
            shape=shape,
            edge_rule=edge_rule,
        )
        start = np.where(np.isfinite(fj.coef), fj.coef, start0)
        etas = []
        for c in sub:
            f1 = fit_planes(
                [c],
                radius,
                init=start,
                n_iter=3,
                depth=[tau],
                shape=shape,
                edge_rule=edge_rule,
            )
            with np.errstate(all="ignore"):
                r1 = np.nanmedian(f1.coef[:n_rest], axis=0)
            etas.append(peak_from_planes(f1.coef, r1, radius)[0][n_rest:])
        diff = etas[0] - etas[1]
        if np.isfinite(diff).sum() >= 10:
            dis[k] = float(np.sqrt(np.nanmean(diff**2)))
    if not np.isfinite(dis).any():
        return DepthCalibration(fallback, cand, dis, int(moving.size))
    best = int(np.nanargmin(dis))
    tau = float(cand[best])
    if 0 < best < cand.size - 1 and np.isfinite(dis[best - 1 : best + 2]).all():
        x, y = cand[best - 1 : best + 2], dis[best - 1 : best + 2]
        a2, a1, _ = np.polyfit(x, y, 2)
        if a2 > 0:
            tau = float(np.clip(-a1 / (2 * a2), x[0], x[2]))
    log.debug(
        "edge depth %.2f mm (camera disagreement %s mm at %s mm, %d frames)",
        tau * 1e3,
        np.array2string(dis * 1e3, precision=3),
        np.array2string(cand * 1e3, precision=1),
        moving.size,
    )
    return DepthCalibration(tau, cand, dis, int(moving.size))
