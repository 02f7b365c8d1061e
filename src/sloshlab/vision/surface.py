"""Liquid peak height from image edges: wall back-projection + plane fit, and the thesis method.

All geometry is in the **container frame**: origin at the centre of the container bottom,
z along the container axis (up), x along the marker's x axis made orthogonal to the axis,
y = z × x. The free surface is modelled as the plane ``z = c + a x + b y``; its highest
point on the wall of radius R is ``c + R sqrt(a^2 + b^2)`` in the direction ``(a, b)``.

Default method (:func:`fit_planes`): every upper-edge pixel is back-projected onto the
known container wall. The visible upper edge is the *far* contact line when the camera is
above the surface plane and the *near* one when it is below; this choice is iterated with
the fit. The plane is fitted robustly (Huber IRLS with a MAD scale) to the wall points of
both cameras at once; one camera alone also works.

Thesis method (:func:`triangulate_midpoints`): the highest liquid pixel of each camera, the
two rays and the midpoint of their common perpendicular. It assumes both cameras see the
same physical point, which is only true with the cameras at the surface height; the
distance between the rays is returned as a quality figure.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, ShapeError

__all__ = [
    "PlaneFit",
    "chord_samples",
    "edge_points",
    "fit_planes",
    "peak_from_planes",
    "ray_mean_terms",
    "triangulate_midpoints",
    "wall_intersections",
]


#: First zero of J1', the radial wavenumber of the first antisymmetric mode (xi_11).
XI_11 = 1.8411837813406593

#: Second zero of J1', the radial wavenumber of the second antisymmetric mode (xi_12).
XI_12 = 5.331442773525033


def bessel_shape(rho: npt.ArrayLike, xi: float = XI_11) -> NDArray[np.float64]:
    """Return ``B(rho) = J1(xi rho) / (rho J1(xi))``, 1 at the wall (``rho = r / R = 1``).

    The first antisymmetric sloshing mode is ``z = c + (a x + b y) B(r / R)``; ``B``
    tends to ``xi / (2 J1(xi)) = 1.582`` at the axis. ``xi = XI_12`` gives the second
    radial mode, whose ``B`` changes sign at ``rho = 3.832 / xi = 0.72``.
    """
    from scipy.special import j1

    r = np.asarray(rho, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(
            r > 1e-9,
            j1(xi * r) / (np.where(r > 1e-9, r, 1.0) * j1(xi)),
            xi / (2.0 * j1(xi)),
        )
    return np.asarray(out, dtype=np.float64)


def wall_intersections(
    origin: npt.ArrayLike, dirs: npt.ArrayLike, radius: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Intersect rays with the infinite cylinder ``x^2 + y^2 = R^2``.

    Parameters
    ----------
    origin : array-like, shape (3,)
        Ray origin (camera centre) in the container frame [m].
    dirs : array-like, shape (..., 3)
        Ray directions (need not be unit).
    radius : float
        Cylinder radius [m].

    Returns
    -------
    near, far : ndarray, shape (..., 3)
        First and second intersection points [m]; NaN where the ray misses.
    offset : ndarray, shape (...)
        Horizontal distance of the ray line from the axis divided by the radius
        (>= 1: miss; close to 1: grazing, ill-conditioned).
    """
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(dirs, dtype=np.float64)
    dx, dy = d[..., 0], d[..., 1]
    A = dx * dx + dy * dy
    B = 2.0 * (o[0] * dx + o[1] * dy)
    C = o[0] ** 2 + o[1] ** 2 - radius**2
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = B * B - 4.0 * A * C
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        t0 = (-B - sq) / (2.0 * A)
        t1 = (-B + sq) / (2.0 * A)
        # distance of the horizontal line from the axis: |o x d|_z / |d_xy|
        offset = np.abs(o[0] * dy - o[1] * dx) / np.sqrt(A) / radius
    near = o + t0[..., None] * d
    far = o + t1[..., None] * d
    bad = ~(t0 > 0)
    near[bad] = np.nan
    far[bad] = np.nan
    return near, far, offset


def edge_points(
    near: NDArray[np.float64],
    far: NDArray[np.float64],
    coef: NDArray[np.float64],
    depth: float,
) -> NDArray[np.float64]:
    """Return the points at path ``depth`` inside the liquid along edge rays.

    Parameters
    ----------
    near, far : ndarray, shape (n, p, 3)
        Entry and exit points of each ray on the cylinder wall, container frame [m]
        (:func:`wall_intersections`); NaN where the ray misses.
    coef : ndarray, shape (n, 3)
        Current plane ``z = c + a x + b y`` of each frame ``(c, a, b)`` [m, -, -].
    depth : float
        Path in the liquid of an edge ray, ``tau`` [m] (0: the wall point itself).

    Returns
    -------
    ndarray, shape (n, p, 3)
        For each ray, the wall point that lies lower relative to the plane (the ray's
        chord is in the liquid from there), moved ``depth`` along the chord towards the
        other wall point; for the edge ray of a plane surface this point is on the plane.
    """
    c, a, b = coef[:, :1], coef[:, 1:2], coef[:, 2:3]
    g_near = near[..., 2] - (c + a * near[..., 0] + b * near[..., 1])
    g_far = far[..., 2] - (c + a * far[..., 0] + b * far[..., 1])
    use_near = (g_near < g_far)[..., None]
    low = np.where(use_near, near, far)
    high = np.where(use_near, far, near)
    if depth == 0.0:
        return np.asarray(low, dtype=np.float64)
    chord = high - low
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = chord / np.linalg.norm(chord, axis=-1, keepdims=True)
    return np.asarray(low + depth * unit, dtype=np.float64)


#: Gauss-Laguerre nodes and weights: ``E[g(l)]`` for ``l`` exponential with mean 1.
_LAGUERRE = np.polynomial.laguerre.laggauss(8)

#: Samples along each chord where :func:`ray_mean_terms` looks for a silhouette.
_SILHOUETTE_SAMPLES = 49


def chord_samples(
    near: NDArray[np.float64], far: NDArray[np.float64], radius: float
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """Bessel design terms at the silhouette search's points along each chord.

    Parameters
    ----------
    near, far : ndarray, shape (n, p, 3)
        Entry and exit points of each ray on the cylinder wall, container frame [m].
    radius : float
        Container radius ``R`` [m].

    Returns
    -------
    xb, yb, z : ndarray, shape (n, p, k), float32
        ``x B(r / R)``, ``y B(r / R)`` and ``z`` [m] at ``k`` evenly spaced points from
        ``near`` to ``far``. They do not depend on the surface, so
        :func:`fit_planes` computes them once for all its iterations.
    """
    sk = np.linspace(0.0, 1.0, _SILHOUETTE_SAMPLES)
    p = near[..., None, :] + sk[:, None] * (far - near)[..., None, :]
    sc = bessel_shape(np.hypot(p[..., 0], p[..., 1]) / radius)
    return (
        (p[..., 0] * sc).astype(np.float32),
        (p[..., 1] * sc).astype(np.float32),
        p[..., 2].astype(np.float32),
    )


def ray_mean_terms(
    near: NDArray[np.float64],
    far: NDArray[np.float64],
    coef: NDArray[np.float64],
    depth: float,
    radius: float,
    samples: tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]
    | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Design terms of the Bessel surface for edge rays whose edge is a mean free path.

    The profile edge (:mod:`sloshlab.vision.edge_model`) sits where a sharp step holds
    the same amount of backdrop as the colour profile down the image column. A ray whose
    wall point is a depth ``d`` below the contact line crosses the free surface after a
    path ``l`` in the liquid, so the edge ray's depth is the mean of ``d(l)`` over the
    distribution of ``l`` (``f'``, the liquid fraction's derivative), and the surface
    must satisfy ``E[z_s(P(l))] = E[P_z(l)]`` along the edge ray ``P(l)``: the mean of
    the surface height along the ray equals the mean of the ray's height. For a plane
    that is the point at ``l = E[l] = depth`` (:func:`edge_points`). For the Bessel
    surface, which is flat across the wall, it is not (Jensen: the curvature across the
    first ``depth`` inside the wall moves the edge). ``l`` is taken exponential with
    mean ``depth`` (Beer-Lambert in one channel, 8-point Gauss-Laguerre), cut at the
    chord's end.

    Silhouette: where the ray comes closest to (or deepest below) the current surface
    inside the cylinder rather than at the wall, the path starts there.

    Parameters
    ----------
    near, far : ndarray, shape (n, p, 3)
        Entry and exit points of each ray on the cylinder wall, container frame [m].
    coef : ndarray, shape (n, 3)
        Current surface ``z = c + (a x + b y) B(r / R)`` of each frame ``(c, a, b)``.
    depth : float
        Mean path in the liquid of an edge ray [m].
    radius : float
        Container radius ``R`` [m].
    samples : tuple of ndarray, optional
        :func:`chord_samples` of ``near, far`` (computed here if not given).

    Returns
    -------
    x, y, z : ndarray, shape (n, p)
        ``E[x B(r / R)]``, ``E[y B(r / R)]`` and ``E[P_z]`` per ray [m]: the surface
        equation is ``z = c + a x + b y`` in these terms, linear in ``(c, a, b)``.
    """
    c, a, b = coef[:, :1], coef[:, 1:2], coef[:, 2:3]
    g_near = near[..., 2] - (c + a * near[..., 0] + b * near[..., 1])
    g_far = far[..., 2] - (c + a * far[..., 0] + b * far[..., 1])
    use_near = (g_near < g_far)[..., None]
    low = np.where(use_near, near, far)
    chord = np.where(use_near, far, near) - low
    length = np.linalg.norm(chord, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = chord / length[..., None]
    # the silhouette: the point of the chord furthest below the current surface
    xb, yb, zb = chord_samples(near, far, radius) if samples is None else samples
    n_s = xb.shape[-1]
    un = use_near[..., 0]
    best_h = np.full(low.shape[:-1], -np.inf)
    best_s = np.zeros(low.shape[:-1])
    for k, sk in enumerate(np.linspace(0.0, 1.0, n_s)):
        # the k-th point from the low wall point: from near, or from far backwards
        j = n_s - 1 - k
        xs = np.where(un, xb[..., k], xb[..., j])
        ys = np.where(un, yb[..., k], yb[..., j])
        zs = np.where(un, zb[..., k], zb[..., j])
        h = c + a * xs + b * ys - zs
        h = np.where(np.isfinite(h), h, -np.inf)
        m = h > best_h + 1e-7
        best_h = np.where(m, h, best_h)
        best_s = np.where(m, sk, best_s)
    inner = (best_s > 0.0) & (best_s < 1.0)
    start = np.where(inner, best_s, 0.0) * length
    low = low + start[..., None] * unit
    rest = length - start
    if depth == 0.0:
        sc = bessel_shape(np.hypot(low[..., 0], low[..., 1]) / radius)
        return low[..., 0] * sc, low[..., 1] * sc, low[..., 2]
    nodes, weights = _LAGUERRE
    xe = np.zeros(low.shape[:-1])
    ye = np.zeros_like(xe)
    ze = np.zeros_like(xe)
    for t, wt in zip(nodes, weights, strict=True):
        p = low + np.minimum(depth * t, rest)[..., None] * unit
        sc = bessel_shape(np.hypot(p[..., 0], p[..., 1]) / radius)
        xe += wt * p[..., 0] * sc
        ye += wt * p[..., 1] * sc
        ze += wt * p[..., 2]
    return xe, ye, ze


@dataclass(frozen=True)
class PlaneFit:
    """Robust plane fits ``z = c + a x + b y``, one per frame.

    Attributes
    ----------
    coef : ndarray, shape (n, 3)
        ``(c, a, b)`` per frame [m, -, -]; NaN where too few points.
    rms : ndarray, shape (n,)
        Robust RMS residual of the inliers [m].
    n_points : ndarray, shape (n,)
        Points used (before weighting).
    inlier_fraction : ndarray, shape (n,)
        Fraction of points within 3 robust sigmas.
    cov : ndarray, shape (n, 3, 3) or None
        Covariance of ``(c, a, b)`` [m^2, m, -]: ``s^2 (A^T W A)^-1`` with the final
        Huber weights and the robust scale ``s``, inflated by ``correlation_length``
        (neighbouring edge columns are not independent); NaN where the fit is NaN.
    levels : ndarray, shape (n, n_cameras) or None
        ``levels="camera"``: each camera's own level ``c_k`` [m] (``coef``'s ``c`` is
        their mean); None for a shared level.
    mode2 : ndarray, shape (n, 2) or None
        ``shape="bessel2"``: the second mode's wall slopes ``(a2, b2)`` (0 in the frames
        that the first mode explains; ``coef``'s ``(a, b)`` already include them);
        None for the other shapes.
    """

    coef: NDArray[np.float64]
    rms: NDArray[np.float64]
    n_points: NDArray[np.int64]
    inlier_fraction: NDArray[np.float64]
    cov: NDArray[np.float64] | None = None
    levels: NDArray[np.float64] | None = None
    mode2: NDArray[np.float64] | None = None


def _nanmedian_rows(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row medians ignoring NaN; NaN (without a warning) for all-NaN rows.

    The same values as ``np.nanmedian(a, axis=1)`` (the mean of the two middle values of
    the finite ones, the middle one for an odd count), from one sort: NaN sorts last.
    ``np.nanmedian`` takes a masked-array path for rows shorter than 600, ten times
    slower.
    """
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] == 0:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.asarray(np.nanmedian(a, axis=1), dtype=np.float64)
    srt = np.sort(a, axis=1)
    k = a.shape[1] - np.isnan(a).sum(axis=1)
    rows = np.arange(a.shape[0])
    lo = srt[rows, np.maximum((k - 1) // 2, 0)]
    hi = srt[rows, np.minimum(k // 2, a.shape[1] - 1)]
    return np.asarray(np.where(k > 0, (lo + hi) / 2.0, np.nan), dtype=np.float64)


#: Weight of the tie between the cameras' levels (``levels="camera"``), relative to one
#: edge point: negligible where a camera has points, and it sets an absent camera's level.
_LEVEL_TIE = 1e-6


def _normal_matrix(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    w: NDArray[np.float64],
    onehot: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Return ``A^T W A`` for ``z = sum_k c_k [point of level k] + a x + b y``.

    Inputs (n, p); ``onehot`` (p, n_lev) says which level each point column has. With
    several levels a weak tie ``_LEVEL_TIE sum_{k<l} (c_k - c_l)^2`` is added.
    """
    n_lev = onehot.shape[1]
    # the entries of A^T W A with A = [onehot | x | y] (n, p, n_lev + 2), summed
    # directly: the level columns are 0/1, so no (n, p, n_lev + 2) array is needed
    wx, wy = w * x, w * y
    s_w, s_x, s_y = w @ onehot, wx @ onehot, wy @ onehot  # (n, n_lev)
    lx, ly = n_lev, n_lev + 1
    M = np.zeros((x.shape[0], n_lev + 2, n_lev + 2))
    k = np.arange(n_lev)
    M[:, k, k] = s_w  # one-hot columns: distinct levels never share a point
    M[:, k, lx] = M[:, lx, k] = s_x
    M[:, k, ly] = M[:, ly, k] = s_y
    M[:, lx, lx] = (wx * x).sum(axis=1)
    M[:, lx, ly] = M[:, ly, lx] = (wx * y).sum(axis=1)
    M[:, ly, ly] = (wy * y).sum(axis=1)
    if n_lev > 1:
        M[:, :n_lev, :n_lev] += _LEVEL_TIE * (
            n_lev * np.eye(n_lev) - np.ones((n_lev, n_lev))
        )
    M += np.eye(n_lev + 2)[None] * 1e-12
    return np.asarray(M, dtype=np.float64)


def _weighted_plane(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    z: NDArray[np.float64],
    w: NDArray[np.float64],
    onehot: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Batched weighted least squares for z = c + a x + b y; inputs (n, p).

    With ``onehot`` (p, n_lev), each point column has its own level ``c_k``; the result
    is then ``(c_1, ..., c_n_lev, a, b)`` per frame.
    """
    oh = np.ones((x.shape[1], 1)) if onehot is None else onehot
    n_lev = oh.shape[1]
    M = _normal_matrix(x, y, w, oh)
    Aw_z = np.concatenate(
        [
            np.einsum("np,pk->nk", w * z, oh),
            np.einsum("np,np->n", w * x, z)[:, None],
            np.einsum("np,np->n", w * y, z)[:, None],
        ],
        axis=1,
    )
    out = np.full((x.shape[0], n_lev + 2), np.nan)
    ok = np.linalg.cond(M) < 1e10
    if ok.any():
        out[ok] = np.linalg.solve(M[ok], Aw_z[ok][..., None])[..., 0]
    return out


def fit_planes(
    cams: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    radius: float,
    *,
    init: npt.ArrayLike,
    max_offset: float = 0.92,
    n_iter: int = 6,
    huber: float = 1.5,
    min_scale: float = 2e-4,
    min_points: int = 8,
    correlation_length: float = 4.0,
    depth: Sequence[float] | None = None,
    shape: Literal["plane", "bessel", "bessel2"] = "plane",
    levels: Literal["shared", "camera"] = "shared",
    edge_rule: Literal["point", "ray_mean"] = "point",
    mode2: npt.ArrayLike | None = None,
) -> PlaneFit:
    """Fit the surface plane per frame to upper-edge rays of one or more cameras.

    Parameters
    ----------
    cams : list of (origin, dirs)
        Per camera: its centre, shape (3,), and the edge-pixel ray directions, shape
        (n_frames, n_cols, 3), in the container frame; NaN rays are ignored.
    radius : float
        Container inner radius [m].
    init : array-like, shape (3,) or (n_frames, 3)
        Initial ``(c, a, b)`` (e.g. the flat rest surface ``(fill_height, 0, 0)``).
    max_offset : float
        Drop rays passing further than this fraction of the radius from the axis
        (grazing rays near the silhouette are ill-conditioned).
    n_iter : int
        Iterations of (near/far choice, Huber IRLS step).
    huber : float
        Huber threshold in robust sigmas.
    min_scale : float
        Floor of the robust scale [m].
    min_points : int
        Frames with fewer valid points get NaN.
    correlation_length : float
        Number of neighbouring edge points whose errors are taken as fully correlated
        (the covariance is multiplied by it).
    depth : sequence of float, optional
        Per camera, the path [m] of an edge ray in the liquid (the forward edge model,
        :mod:`sloshlab.vision.edge_model`): each ray's wall point is the one below the
        current plane, moved that far along its chord. Without it, the wall back-
        projection: the far wall point for a camera above the plane, the near one below.
    shape : {"plane", "bessel"}
        Surface shape: the plane ``z = c + a x + b y``, or the first antisymmetric
        Bessel mode ``z = c + (a x + b y) B(r)`` with :func:`bessel_shape` ``B``, which
        is the same on the wall (so ``coef`` and :func:`peak_from_planes` keep their
        meaning) and flat across the wall (``d/dr (r B) = 0`` at ``r = R``). It matters
        only for points off the wall (``depth`` > 0). ``bessel2`` (needs ``depth``)
        adds the second antisymmetric mode, ``(a2 x + b2 y) B2(r)`` with ``xi_12 =
        5.3314``, in the frames where it lowers the first mode's inlier RMS residual by
        :data:`MODE2_GAIN` or more: its curvature inside the wall is 11 times the first
        mode's, and where it opposes the first mode at the wall the surface inside rises
        above the contact line, so a camera's upper edge is that silhouette, which no
        first-mode surface gives. It always uses the ``ray_mean`` rule (the silhouette
        is what it needs) and starts each frame again from its neighbours' solutions.
        ``coef`` is the surface on the wall, ``(c, a1 + a2, b1 + b2)``.
    levels : {"shared", "camera"}
        ``"shared"``: one level ``c`` for all cameras. ``"camera"``: each camera's
        points get their own level ``c_k`` (a nuisance parameter: an edge that sits the
        same distance below the contact line all along the wall that camera sees, which
        differs between cameras when the surface tilts), and the slopes are shared; use
        it with :func:`peak_from_planes` ``level="rest"``. Where a camera has no points
        in a frame its level follows the others' (a weak tie between the levels).
    edge_rule : {"point", "ray_mean"}
        With ``depth`` and ``shape="bessel"``: ``"point"`` fits the surface through the
        point at path ``depth`` along each edge ray; ``"ray_mean"`` makes the surface's
        mean height along the ray's exponential path distribution equal the ray's, from
        its silhouette point where it has one (:func:`ray_mean_terms`). The two are the
        same for a plane, so ``shape="plane"`` ignores it.
    mode2 : array-like, shape (n_frames, 2), optional
        ``shape="bessel2"``: hold the second mode's wall slopes ``(a2, b2)`` at these
        values (e.g. a joint fit's :attr:`PlaneFit.mode2`, for one camera alone) and
        fit the rest; ``init`` is then the surface on the wall, and the fit is a refit
        from it in ``n_iter`` steps, without restarts. Default: fitted, with
        :data:`_TWO_MODE_ITER` steps per start (``n_iter`` is not used).

    Returns
    -------
    PlaneFit

    Raises
    ------
    ShapeError
        ``depth`` or ``mode2`` does not match the cameras or the frames.
    ConfigError
        An unknown ``shape``, ``levels`` or ``edge_rule``, or ``shape="bessel2"``
        without ``depth``.
    """
    if depth is not None and len(depth) != len(cams):
        msg = f"depth has {len(depth)} values for {len(cams)} cameras"
        raise ShapeError(msg)
    if levels not in ("shared", "camera"):
        msg = f"levels must be 'shared' or 'camera', got {levels!r}"
        raise ConfigError(msg)
    if edge_rule not in ("point", "ray_mean"):
        msg = f"edge_rule must be 'point' or 'ray_mean', got {edge_rule!r}"
        raise ConfigError(msg)
    if shape not in ("plane", "bessel", "bessel2"):
        msg = f"shape must be 'plane', 'bessel' or 'bessel2', got {shape!r}"
        raise ConfigError(msg)
    if shape == "bessel2":
        return _fit_planes_bessel2(
            cams,
            radius,
            init=init,
            max_offset=max_offset,
            n_iter=n_iter,
            huber=huber,
            min_scale=min_scale,
            min_points=min_points,
            correlation_length=correlation_length,
            depth=depth,
            levels=levels,
            mode2=mode2,
        )
    ray_mean = edge_rule == "ray_mean" and shape == "bessel" and depth is not None
    pts = []
    samples = []
    for origin, dirs in cams:
        near, far, off = wall_intersections(origin, dirs, radius)
        keep = off < max_offset
        near[~keep] = np.nan
        far[~keep] = np.nan
        pts.append((np.asarray(origin, float), near, far))
        samples.append(chord_samples(near, far, radius) if ray_mean else None)
    n = pts[0][1].shape[0]
    n_lev = len(pts) if levels == "camera" else 1
    # which level each point column belongs to: (n_cols_total, n_lev) one-hot
    onehot = np.concatenate(
        [
            np.tile(np.eye(n_lev)[k if n_lev > 1 else 0], (near.shape[1], 1))
            for k, (_, near, _) in enumerate(pts)
        ],
        axis=0,
    )
    init_c = np.broadcast_to(np.asarray(init, dtype=np.float64), (n, 3))
    coef = init_c.copy()
    lev = np.repeat(coef[:, :1], n_lev, axis=1)
    x = y = z = w = None
    for _ in range(n_iter):
        xs, ys, zs = [], [], []
        for k, (origin, near, far) in enumerate(pts):
            ck = coef.copy()
            ck[:, 0] = lev[:, k if n_lev > 1 else 0]
            if ray_mean:
                assert depth is not None
                xk, yk, zk = ray_mean_terms(
                    near, far, ck, float(depth[k]), radius, samples[k]
                )
            else:
                if depth is not None:
                    sel = edge_points(near, far, ck, float(depth[k]))
                else:
                    plane_at_cam = (
                        ck[:, 0] + ck[:, 1] * origin[0] + ck[:, 2] * origin[1]
                    )
                    above = (origin[2] > plane_at_cam)[:, None, None]
                    sel = np.where(above, far, near)
                xk, yk, zk = sel[..., 0], sel[..., 1], sel[..., 2]
                if shape == "bessel":
                    # z = c + (a x + b y) B(r): the first antisymmetric mode, the plane
                    # at the wall
                    sc = bessel_shape(np.hypot(xk, yk) / radius)
                    xk, yk = xk * sc, yk * sc
            xs.append(xk)
            ys.append(yk)
            zs.append(zk)
        x, y, z = (np.concatenate(v, axis=1) for v in (xs, ys, zs))
        valid = np.isfinite(z)
        xv, yv, zv = (np.where(valid, v, 0.0) for v in (x, y, z))
        pred = lev @ onehot.T + coef[:, 1:2] * xv + coef[:, 2:3] * yv
        r = np.where(valid, zv - np.nan_to_num(pred), np.nan)
        with np.errstate(all="ignore"):
            scale = np.maximum(1.4826 * _nanmedian_rows(np.abs(r)), min_scale)
        scale = np.where(np.isfinite(scale), scale, min_scale)
        u = np.abs(np.nan_to_num(r)) / (huber * scale[:, None])
        w = np.where(valid, np.where(u <= 1.0, 1.0, 1.0 / np.maximum(u, 1e-12)), 0.0)
        new = _weighted_plane(xv, yv, zv, w, onehot)
        ok = np.isfinite(new).all(axis=1) & (valid.sum(axis=1) >= min_points)
        lev[ok] = new[ok, :n_lev]
        coef[ok, 1:] = new[ok, n_lev:]
        coef[ok, 0] = lev[ok].mean(axis=1)
        coef[~ok] = np.nan
        coef_nan = ~np.isfinite(coef).all(axis=1)
        coef[coef_nan] = init_c[coef_nan]
        lev[coef_nan] = init_c[coef_nan, :1]
    assert x is not None and y is not None and z is not None
    valid = np.isfinite(z)
    xv, yv, zv = (np.where(valid, v, 0.0) for v in (x, y, z))
    pred = lev @ onehot.T + coef[:, 1:2] * xv + coef[:, 2:3] * yv
    r = np.where(valid, zv - pred, np.nan)
    with np.errstate(all="ignore"):
        scale = np.maximum(1.4826 * _nanmedian_rows(np.abs(r)), min_scale)
        inl = valid & (np.abs(np.nan_to_num(r, nan=np.inf)) <= 3 * scale[:, None])
        n_pts = valid.sum(axis=1)
        rms = np.sqrt(
            np.nansum(np.where(inl, r, 0.0) ** 2, axis=1) / np.maximum(inl.sum(1), 1)
        )
        frac = inl.sum(axis=1) / np.maximum(n_pts, 1)
        u = np.abs(np.nan_to_num(r)) / (huber * scale[:, None])
        w = np.where(valid, np.where(u <= 1.0, 1.0, 1.0 / np.maximum(u, 1e-12)), 0.0)
    M = _normal_matrix(xv, yv, w, onehot)
    cov = np.full((n, 3, 3), np.nan)
    okc = np.linalg.cond(M) < 1e10
    if okc.any():
        full = (
            np.linalg.inv(M[okc])
            * (scale[okc, None, None] ** 2)
            * max(correlation_length, 1.0)
        )
        # (c, a, b) with c the mean of the levels
        J = np.zeros((3, n_lev + 2))
        J[0, :n_lev] = 1.0 / n_lev
        J[1, n_lev] = J[2, n_lev + 1] = 1.0
        cov[okc] = J @ full @ J.T
    bad = n_pts < min_points
    coef[bad] = np.nan
    rms[bad] = np.nan
    cov[bad] = np.nan
    lev[bad] = np.nan
    return PlaneFit(
        coef,
        rms,
        n_pts.astype(np.int64),
        frac,
        cov,
        lev if levels == "camera" else None,
    )


#: ``shape="bessel2"``: the second mode is used in a frame only where it lowers the first
#: mode's inlier RMS residual by at least this factor. Chosen on both generators (issue 15,
#: Session 6): generator 2's interior silhouettes read 2-3x; generator 1's Bessel takes,
#: which have no second mode, use it in 0-8 % of their frames.
MODE2_GAIN = 1.4

#: ``shape="bessel2"``: Huber IRLS steps per start, restarts from the neighbouring frames.
_TWO_MODE_ITER = 12
_TWO_MODE_SWEEPS = 2

#: ``shape="bessel2"``: frames per block (bounds the chord samples' memory).
_TWO_MODE_BLOCK = 48


def _two_mode_samples(
    near: NDArray[np.float64], far: NDArray[np.float64], radius: float
) -> NDArray[np.float32]:
    """Design terms ``(x B1, y B1, x B2, y B2, z)`` at points along each chord.

    Returns shape (5, n, p, k), float32, at ``k`` evenly spaced points from ``near`` to
    ``far`` (:data:`_SILHOUETTE_SAMPLES`); they do not depend on the surface.
    """
    sk = np.linspace(0.0, 1.0, _SILHOUETTE_SAMPLES)
    p = near[..., None, :] + sk[:, None] * (far - near)[..., None, :]
    rho = np.hypot(p[..., 0], p[..., 1]) / radius
    b1, b2 = bessel_shape(rho), bessel_shape(rho, XI_12)
    return np.stack(
        [p[..., 0] * b1, p[..., 1] * b1, p[..., 0] * b2, p[..., 1] * b2, p[..., 2]]
    ).astype(np.float32)


def _two_mode_terms(
    near: NDArray[np.float64],
    far: NDArray[np.float64],
    samples: NDArray[np.float32],
    level: NDArray[np.float64],
    slopes: NDArray[np.float64],
    depth: float,
    radius: float,
) -> NDArray[np.float64]:
    """Ray-mean design terms of one camera's edge rays on the two-mode surface.

    The surface is ``z = c + (a1 x + b1 y) B1(r) + (a2 x + b2 y) B2(r)`` with
    ``slopes = (a1, b1, a2, b2)`` per frame, shape (n, 4), and ``level`` ``c``, shape
    (n,). As :func:`ray_mean_terms`: the chord is in the liquid from the wall point
    lower relative to the surface (on the wall both modes are the plane
    ``(a1 + a2, b1 + b2)``), from its point deepest below the surface where that lies
    inside the cylinder (a silhouette), and the terms are means over an exponential
    path of mean ``depth``, cut at the chord's end. Returns shape (5, n, p): ``E[x B1]``,
    ``E[y B1]``, ``E[x B2]``, ``E[y B2]``, ``E[P_z]``. The terms at each node are
    interpolated linearly between ``samples`` (:func:`_two_mode_samples`, about 2 mm
    apart on the chord; ``x``, ``y``, ``z`` are linear along it, so only the Bessel
    factors are interpolated).
    """
    c = level[:, None]
    aw = (slopes[:, 0] + slopes[:, 2])[:, None]
    bw = (slopes[:, 1] + slopes[:, 3])[:, None]
    g_near = near[..., 2] - (c + aw * near[..., 0] + bw * near[..., 1])
    g_far = far[..., 2] - (c + aw * far[..., 0] + bw * far[..., 1])
    use_near = g_near < g_far
    length = np.linalg.norm(far - near, axis=-1)
    k = samples.shape[-1]
    # depth below the surface at the samples, from the low wall point on
    sl = slopes.T.astype(np.float32)[:, :, None, None]
    h = (c[..., None].astype(np.float32) - samples[4]) + (sl * samples[:4]).sum(axis=0)
    h = np.where(use_near[..., None], h, h[..., ::-1])
    h = np.where(np.isfinite(h), h, -np.inf)
    j = np.argmax(h, axis=-1)
    deeper = np.take_along_axis(h, j[..., None], axis=-1)[..., 0] > h[..., 0] + 1e-7
    inner = deeper & (j > 0) & (j < k - 1)
    # the deepest point between the samples: the parabola through the three around it
    jc = np.clip(j, 1, k - 2)
    hm, h0, hp = (
        np.take_along_axis(h, (jc + d)[..., None], axis=-1)[..., 0] for d in (-1, 0, 1)
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        step = np.clip(0.5 * (hm - hp) / (hm - 2.0 * h0 + hp), -0.5, 0.5)
    step = np.where(np.isfinite(step), step, 0.0)
    s0 = np.where(inner, (j + step) / (k - 1), 0.0)
    if depth == 0.0:
        nodes, weights = np.zeros(1), np.ones(1)
    else:
        nodes, weights = _LAGUERRE
    with np.errstate(invalid="ignore", divide="ignore"):
        # fraction of the chord from the low point at each node, cut at the chord's end
        frac = s0[..., None] + np.minimum(
            depth * nodes / length[..., None], 1.0 - s0[..., None]
        )
    q = np.where(use_near[..., None], frac, 1.0 - frac) * (k - 1)
    q = np.nan_to_num(q, nan=0.0)
    idx = np.clip(np.floor(q), 0, k - 2).astype(np.intp)
    w = q - idx
    out = np.empty((5, *length.shape))
    for t in range(5):
        lo = np.take_along_axis(samples[t], idx, axis=-1)
        hi = np.take_along_axis(samples[t], idx + 1, axis=-1)
        out[t] = ((1.0 - w) * lo + w * hi) @ weights
    out[:, ~np.isfinite(length)] = np.nan
    return out


@dataclass(frozen=True)
class _TwoModeResult:
    """One start of the two-mode IRLS: parameters and final statistics per frame."""

    par: NDArray[np.float64]  # (n, n_lev + 4): levels, a1, b1, a2, b2
    rms: NDArray[np.float64]
    frac: NDArray[np.float64]
    n_points: NDArray[np.int64]
    cov: NDArray[np.float64]  # (n, 3, 3) of (c, a1 + a2, b1 + b2)


def _two_mode_irls(
    pts: list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float32]]],
    radius: float,
    par0: NDArray[np.float64],
    depth: Sequence[float],
    n_lev: int,
    *,
    free2: bool,
    huber: float,
    min_scale: float,
    min_points: int,
    correlation_length: float,
    n_iter: int = _TWO_MODE_ITER,
) -> _TwoModeResult:
    """Huber IRLS of the two-mode surface on a block of frames, from ``par0``.

    ``free2=False`` holds ``(a2, b2)`` at ``par0``'s values (a first-mode fit on top of
    a known second mode).
    """
    n = par0.shape[0]
    npar = n_lev + 4
    free = np.ones(npar, dtype=bool)
    if not free2:
        free[n_lev + 2 :] = False
    par = par0.copy()

    def design() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        blocks_a, blocks_z = [], []
        for k, (near, far, smp) in enumerate(pts):
            lev = par[:, k if n_lev > 1 else 0]
            e = _two_mode_terms(
                near, far, smp, lev, par[:, n_lev:], float(depth[k]), radius
            )
            a = np.zeros((*e.shape[1:], npar))
            a[..., k if n_lev > 1 else 0] = 1.0
            a[..., n_lev:] = np.moveaxis(e[:4], 0, -1)
            blocks_a.append(a)
            blocks_z.append(e[4])
        return np.concatenate(blocks_a, axis=1), np.concatenate(blocks_z, axis=1)

    def residuals(
        a: NDArray[np.float64], z: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
        valid = np.isfinite(z) & np.isfinite(a).all(axis=-1)
        r = np.where(valid, z - np.einsum("npk,nk->np", np.nan_to_num(a), par), np.nan)
        with np.errstate(all="ignore"):
            scale = np.maximum(1.4826 * _nanmedian_rows(np.abs(r)), min_scale)
        return valid, r, np.where(np.isfinite(scale), scale, min_scale)

    def normal(a: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
        m = np.einsum("np,npi,npj->nij", w, a, a)
        if n_lev > 1:
            m[:, :n_lev, :n_lev] += _LEVEL_TIE * (
                n_lev * np.eye(n_lev) - np.ones((n_lev, n_lev))
            )
        return np.asarray(m + np.eye(npar)[None] * 1e-12, dtype=np.float64)

    for it in range(n_iter + 1):
        a, z = design()
        valid, r, scale = residuals(a, z)
        u = np.abs(np.nan_to_num(r)) / (huber * scale[:, None])
        w = np.where(valid, np.where(u <= 1.0, 1.0, 1.0 / np.maximum(u, 1e-12)), 0.0)
        if it == n_iter:
            break
        a0 = np.where(valid[..., None], a, 0.0)
        zk = np.where(valid, z, 0.0) - np.einsum(
            "npk,nk->np", a0[..., ~free], par[:, ~free]
        )
        af = a0[..., free]
        m = normal(a0, w)[:, free][:, :, free]
        rhs = np.einsum("np,npi,np->ni", w, af, zk)
        ok = (valid.sum(axis=1) >= min_points) & (np.linalg.cond(m) < 1e12)
        if ok.any():
            sol = np.linalg.solve(m[ok], rhs[ok][..., None])[..., 0]
            upd = par[ok]
            upd[:, free] = sol
            par[ok] = np.where(np.isfinite(upd), upd, par[ok])
    n_pts = valid.sum(axis=1)
    inl = valid & (np.abs(np.nan_to_num(r, nan=np.inf)) <= 3 * scale[:, None])
    rms = np.sqrt(
        np.nansum(np.where(inl, r, 0.0) ** 2, axis=1) / np.maximum(inl.sum(axis=1), 1)
    )
    frac = inl.sum(axis=1) / np.maximum(n_pts, 1)
    m = normal(np.where(valid[..., None], a, 0.0), w)[:, free][:, :, free]
    # (c, a_w, b_w) from the free parameters: c the mean level, a_w = a1 + a2, ...
    jac = np.zeros((3, npar))
    jac[0, :n_lev] = 1.0 / n_lev
    jac[1, n_lev] = jac[1, n_lev + 2] = 1.0
    jac[2, n_lev + 1] = jac[2, n_lev + 3] = 1.0
    jac = jac[:, free]
    cov = np.full((n, 3, 3), np.nan)
    okc = np.linalg.cond(m) < 1e12
    if okc.any():
        full = (
            np.linalg.inv(m[okc])
            * scale[okc, None, None] ** 2
            * max(correlation_length, 1.0)
        )
        cov[okc] = jac @ full @ jac.T
    bad = n_pts < min_points
    par[bad] = np.nan
    rms[bad] = np.nan
    return _TwoModeResult(par, rms, frac, n_pts.astype(np.int64), cov)


_TWO_MODE_FIELDS = ("par", "rms", "frac", "n_points", "cov")

#: ``shape="bessel2"``: a frame is restarted from its neighbours' solutions when its
#: inlier RMS exceeds the block's median by this factor.
_RESTART_RMS = 1.2


def _take(res: _TwoModeResult, sel: NDArray[np.bool_]) -> _TwoModeResult:
    """Return the frames ``sel`` of ``res``."""
    return _TwoModeResult(*(getattr(res, f)[sel] for f in _TWO_MODE_FIELDS))


def _put(
    res: _TwoModeResult, sel: NDArray[np.bool_], new: _TwoModeResult
) -> _TwoModeResult:
    """Return ``res`` with the frames ``sel`` replaced by ``new``."""
    out = []
    for f in _TWO_MODE_FIELDS:
        a = getattr(res, f).copy()
        a[sel] = getattr(new, f)
        out.append(a)
    return _TwoModeResult(*out)


def _two_mode_starts(
    blk: list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float32]]],
    radius: float,
    par0: NDArray[np.float64],
    depth: Sequence[float],
    n_lev: int,
    *,
    free2: bool,
    **kw: float | int,
) -> _TwoModeResult:
    """:func:`_two_mode_irls` from ``par0``, then from each frame's neighbours' results.

    The edge's wall side and its silhouette depend on the surface, so one start can end
    in a surface that explains a frame's edge worse than its neighbour's does. Each
    sweep restarts the frames whose inlier RMS is more than :data:`_RESTART_RMS` times
    the block's median from the previous and then the next frame's solution, and keeps
    the lower RMS.
    """

    def run(sel: NDArray[np.bool_], start: NDArray[np.float64]) -> _TwoModeResult:
        sub = [(near[sel], far[sel], smp[:, sel]) for near, far, smp in blk]
        return _two_mode_irls(
            sub,
            radius,
            start,
            depth,
            n_lev,
            free2=free2,
            huber=float(kw["huber"]),
            min_scale=float(kw["min_scale"]),
            min_points=int(kw["min_points"]),
            correlation_length=float(kw["correlation_length"]),
        )

    n = par0.shape[0]
    best = run(np.ones(n, dtype=bool), par0)
    for _ in range(_TWO_MODE_SWEEPS):
        for shift in (1, -1):
            with np.errstate(invalid="ignore"):
                sel = ~(best.rms <= _RESTART_RMS * np.nanmedian(best.rms))
            if not sel.any() or sel.all():
                continue
            start = np.roll(best.par, shift, axis=0)
            start = np.where(np.isfinite(start), start, par0)
            if not free2:
                start[:, n_lev + 2 :] = par0[:, n_lev + 2 :]
            new = run(sel, start[sel])
            old = _take(best, sel)
            better = np.isfinite(new.rms) & ~(new.rms >= old.rms - 1e-9)
            idx = np.flatnonzero(sel)[better]
            mask = np.zeros(n, dtype=bool)
            mask[idx] = True
            best = _put(best, mask, _take(new, better))
    return best


def _fit_two_modes(
    pts: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    radius: float,
    init: NDArray[np.float64],
    depth: Sequence[float],
    n_lev: int,
    mode2: NDArray[np.float64] | None,
    **kw: float | int,
) -> PlaneFit:
    """``fit_planes(shape="bessel2")``: the first mode, and the second where needed.

    Frames are fitted in blocks of :data:`_TWO_MODE_BLOCK` (the chord samples of a
    block are computed once for all its starts).
    """
    n = init.shape[0]
    par0 = np.zeros((n, n_lev + 4))
    par0[:, :n_lev] = init[:, :1]
    par0[:, n_lev : n_lev + 2] = init[:, 1:]
    if mode2 is not None:
        par0[:, n_lev + 2 :] = np.nan_to_num(mode2)
        par0[:, n_lev : n_lev + 2] -= par0[:, n_lev + 2 :]
    parts = []
    for i0 in range(0, n, _TWO_MODE_BLOCK):
        sl = slice(i0, min(i0 + _TWO_MODE_BLOCK, n))
        blk = [
            (near[sl], far[sl], _two_mode_samples(near[sl], far[sl], radius))
            for near, far in pts
        ]
        if mode2 is not None:
            # a refit from ``init`` (one camera started from the joint fit)
            parts.append(
                _two_mode_irls(
                    blk,
                    radius,
                    par0[sl],
                    depth,
                    n_lev,
                    free2=False,
                    huber=float(kw["huber"]),
                    min_scale=float(kw["min_scale"]),
                    min_points=int(kw["min_points"]),
                    correlation_length=float(kw["correlation_length"]),
                    n_iter=int(kw["n_iter"]),
                )
            )
            continue
        one = _two_mode_starts(blk, radius, par0[sl], depth, n_lev, free2=False, **kw)
        start = np.where(np.isfinite(one.par), one.par, par0[sl])
        two = _two_mode_starts(blk, radius, start, depth, n_lev, free2=True, **kw)
        with np.errstate(invalid="ignore", divide="ignore"):
            use2 = np.nan_to_num(one.rms / two.rms) >= MODE2_GAIN
        parts.append(_put(one, use2, _take(two, use2)))
    res = _TwoModeResult(
        *(np.concatenate([getattr(p, f) for p in parts]) for f in _TWO_MODE_FIELDS)
    )
    par = res.par
    lev = par[:, :n_lev]
    coef = np.column_stack(
        [
            lev.mean(axis=1),
            par[:, n_lev] + par[:, n_lev + 2],
            par[:, n_lev + 1] + par[:, n_lev + 3],
        ]
    )
    return PlaneFit(
        coef,
        res.rms,
        res.n_points,
        res.frac,
        res.cov,
        lev if n_lev > 1 else None,
        par[:, n_lev + 2 :].copy(),
    )


def _fit_planes_bessel2(
    cams: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    radius: float,
    *,
    init: npt.ArrayLike,
    max_offset: float,
    n_iter: int,
    huber: float,
    min_scale: float,
    min_points: int,
    correlation_length: float,
    depth: Sequence[float] | None,
    levels: Literal["shared", "camera"],
    mode2: npt.ArrayLike | None,
) -> PlaneFit:
    """:func:`fit_planes` with ``shape="bessel2"`` (arguments checked there)."""
    if depth is None:
        msg = "shape='bessel2' needs an edge depth (depth=...), got None"
        raise ConfigError(msg)
    pts = []
    for origin, dirs in cams:
        near, far, off = wall_intersections(origin, dirs, radius)
        keep = off < max_offset
        near[~keep] = np.nan
        far[~keep] = np.nan
        pts.append((near, far))
    n = pts[0][0].shape[0]
    m2 = None
    if mode2 is not None:
        m2 = np.asarray(mode2, dtype=np.float64)
        if m2.shape != (n, 2):
            msg = f"Expected mode2 with shape ({n}, 2), got shape {m2.shape}"
            raise ShapeError(msg)
    init_c = np.array(np.broadcast_to(np.asarray(init, dtype=np.float64), (n, 3)))
    return _fit_two_modes(
        pts,
        radius,
        init_c,
        depth,
        len(pts) if levels == "camera" else 1,
        m2,
        n_iter=n_iter,
        huber=huber,
        min_scale=min_scale,
        min_points=min_points,
        correlation_length=correlation_length,
    )


def peak_from_planes(
    coef: npt.ArrayLike,
    rest: npt.ArrayLike,
    radius: float,
    *,
    level: Literal["rest", "fit"] = "fit",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sloshing height and peak point from plane coefficients.

    Parameters
    ----------
    coef : array-like, shape (n, 3)
        ``(c, a, b)`` per frame.
    rest : array-like, shape (3,)
        ``(c0, a0, b0)`` of the rest surface (median over frames at rest).
    radius : float
        Container radius [m].
    level : {"fit", "rest"}
        ``"fit"``: the surface's level on the axis is the fitted ``c``, so
        ``eta = (c - c0) + R |(a - a0, b - b0)|``. ``"rest"``: it is the rest level
        ``c0``, so ``eta = R |(a - a0, b - b0)|``: a plane (or any m = 1 mode shape, whose
        mean over the cross-section is zero) keeps the liquid's volume only with
        ``c = c0``, and a level error of the edge (an edge offset the same along the
        wall) then cannot enter the height.

    Returns
    -------
    eta : ndarray, shape (n,)
        Height of the highest point of the contact line above rest [m].
    peak : ndarray, shape (n, 3)
        Peak point on the wall in the container frame [m]: ``R (a, b)/|(a, b)|`` (the
        tilt relative to rest), ``z = c0 + eta``; x = y = 0 for a flat surface.
    """
    if level not in ("rest", "fit"):
        msg = f"level must be 'rest' or 'fit', got {level!r}"
        raise ConfigError(msg)
    cf = np.asarray(coef, dtype=np.float64)
    r0 = np.asarray(rest, dtype=np.float64)
    g = cf[:, 1:] - r0[1:]
    mag = np.hypot(g[:, 0], g[:, 1])
    eta = radius * mag
    if level == "fit":
        eta = eta + (cf[:, 0] - r0[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        dirn = np.where(mag[:, None] > 0, g / mag[:, None], 0.0)
    peak = np.concatenate([radius * dirn, (r0[0] + eta)[:, None]], axis=1)
    return eta, peak


def triangulate_midpoints(
    o1: npt.ArrayLike, d1: npt.ArrayLike, o2: npt.ArrayLike, d2: npt.ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Midpoints of the common perpendiculars of ray pairs (thesis §3.3.3).

    Parameters
    ----------
    o1, o2 : array-like, shape (3,)
        Camera centres [m].
    d1, d2 : array-like, shape (n, 3)
        Ray directions.

    Returns
    -------
    points : ndarray, shape (n, 3)
        Midpoints [m] (NaN for parallel or NaN rays).
    gap : ndarray, shape (n,)
        Distance between the two rays at their closest approach [m].
    """
    p1, p2 = np.asarray(o1, float), np.asarray(o2, float)
    u = np.asarray(d1, float)
    v = np.asarray(d2, float)
    w0 = p1 - p2
    a = np.sum(u * u, -1)
    b = np.sum(u * v, -1)
    c = np.sum(v * v, -1)
    d = np.sum(u * w0, -1)
    e = np.sum(v * w0, -1)
    den = a * c - b * b
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(den > 1e-15, (b * e - c * d) / den, np.nan)
        t = np.where(den > 1e-15, (a * e - b * d) / den, np.nan)
    q1 = p1 + s[:, None] * u
    q2 = p2 + t[:, None] * v
    return 0.5 * (q1 + q2), np.linalg.norm(q1 - q2, axis=-1)
