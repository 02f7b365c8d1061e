"""Synthetic two-camera sloshing experiments: a numpy ray-caster and a PyAV writer.

The renderer is the project's test fixture generator. It is written independently of the
measurement code (its own ray/cylinder algebra) so that a bug in one does not cancel a bug
in the other. It models

* two cameras with OpenCV intrinsics (lens distortion included, via
  :meth:`CameraIntrinsics.rays`) and known ``marker2cam`` poses;
* an ArUco marker card (vertical, Y up) in front of the container;
* a transparent cylindrical container (wall absorption darkens its silhouettes) in front
  of a white backdrop and on a grey base;
* a dyed liquid whose free surface is the plane ``z = h0 + a x + b y`` in the container
  frame (a plane through the axis keeps the volume) or, with
  ``SurfaceMotion(shape="bessel")``, the first antisymmetric sloshing mode
  ``z = h0 + (a x + b y) J1(xi r / R) / (J1(xi) r / R)`` with the same contact line
  (flat across the wall), with Beer-Lambert absorption per colour channel along each
  ray's path through the liquid, supersampled;
* sensor noise, an optional lighting ramp (per-channel gain that changes in time) and
  H.264 compression;
* an audio scene (room noise, a hum sweep, claps) heard by both cameras, each with its
  own gain, filter and noise, recorded with a known start offset and encoded as AAC.

Refraction, the meniscus and specular highlights are not modelled.

Timelines: the left file's time is the master time; the right camera starts recording
``offset`` seconds later, so ``t_left = t_right + offset`` (the convention of
:mod:`sloshlab.vision.sync`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.vision.cameras import CameraIntrinsics, write_intrinsics

__all__ = [
    "LAB_GOPRO_INTRINSICS_1080P",
    "SurfaceMotion",
    "SyntheticExperiment",
    "SyntheticRig",
    "default_rig",
    "render_marker_view",
    "write_synthetic_experiment",
]


def _lab_gopro() -> CameraIntrinsics:
    # The lab's right-GoPro calibration (MATLAB cameraParameters, 1-based pixels),
    # GoProRightParams_VideoMode.mat: K = [[905.239, 0, 961.994], [0, 922.840, 558.007]],
    # radial (0.0158, -0.0567), no tangential distortion, 1920x1080. 1 is subtracted from
    # cx, cy for OpenCV's 0-based pixels.
    K = np.array(
        [
            [905.2390669976882, 0.0, 961.9940767466127 - 1.0],
            [0.0, 922.840377294145, 558.0065441109017 - 1.0],
            [0.0, 0.0, 1.0],
        ]
    )
    D = np.array([0.01579961313277135, -0.05673932544780821, 0.0, 0.0, 0.0])
    return CameraIntrinsics(K, D, 1920, 1080, "pinhole")


#: The lab's GoPro Hero 8 intrinsics (1920x1080, linear mode), OpenCV convention.
LAB_GOPRO_INTRINSICS_1080P = _lab_gopro()


def _look_at(
    center: NDArray[np.float64], target: NDArray[np.float64]
) -> NDArray[np.float64]:
    """marker2cam for a level camera at ``center`` looking at ``target`` (marker Y up)."""
    z = target - center
    z /= np.linalg.norm(z)
    x = np.cross(z, np.array([0.0, 1.0, 0.0]))  # image right, horizontal
    x /= np.linalg.norm(x)
    y = np.cross(z, x)  # image down
    R_cam2marker = np.stack([x, y, z], axis=1)
    T = np.eye(4)
    T[:3, :3] = R_cam2marker.T
    T[:3, 3] = -R_cam2marker.T @ center
    return T


@dataclass(frozen=True)
class SurfaceMotion:
    """Known free-surface motion: rest, then a damped rotating tilt.

    The surface plane is ``z = h0 + a(t) x + b(t) y`` (container frame) with
    ``a = A e^{-s/tau} sin(2 pi f s)``, ``b = B e^{-s/tau} sin(2 pi f s + phase)``,
    ``s = t - t_start`` (zero before ``t_start``). The peak height above rest is
    ``eta = R sqrt(a^2 + b^2)``, on the wall, for both shapes.

    Parameters
    ----------
    t_start : float
        Master time at which the motion starts [s].
    amplitude : tuple of float
        Peak slopes ``(A, B)`` [-].
    frequency : float
        Oscillation frequency [Hz].
    decay : float
        Decay time constant [s].
    phase : float
        Phase of ``b`` relative to ``a`` [rad].
    shape : {"plane", "bessel"}
        ``"plane"``: the tilting plane. ``"bessel"``: the first antisymmetric mode
        ``z = h0 + (a x + b y) J1(xi r / R) / (J1(xi) r / R)``, ``xi = 1.8412`` (the first
        zero of ``J1'``), which has the plane's contact line on the wall and is flat
        across it, as a real liquid's first mode.
    """

    t_start: float = 1.0
    amplitude: tuple[float, float] = (0.2, 0.12)
    frequency: float = 3.0
    decay: float = 2.5
    phase: float = 1.1
    shape: Literal["plane", "bessel"] = "plane"

    def slopes(self, t: npt.ArrayLike) -> NDArray[np.float64]:
        """Surface slopes ``(a, b)``, shape ``(n, 2)``, at master times ``t`` (n,) [s]."""
        s = np.asarray(t, dtype=np.float64) - self.t_start
        env = np.where(s > 0, np.exp(-np.maximum(s, 0) / self.decay), 0.0)
        w = 2 * np.pi * self.frequency
        a = self.amplitude[0] * env * np.sin(w * s)
        b = self.amplitude[1] * env * np.sin(w * s + self.phase) * (s > 0)
        return np.stack([a, b], axis=-1)


@dataclass(frozen=True)
class SyntheticRig:
    """Geometry of a synthetic two-camera rig (all lengths in metres).

    Attributes
    ----------
    intrinsics : CameraIntrinsics
        Used by both cameras (as in the lab).
    marker2cam_left, marker2cam_right : ndarray, shape (4, 4)
        Camera poses.
    marker_size : float
        Side of the black marker square [m].
    marker_id : int
        ArUco id (dictionary ``DICT_6X6_250``).
    radius : float
        Inner radius of the container [m].
    fill_height : float
        Rest liquid height [m].
    container_height : float
        Height of the container wall [m].
    wall_thickness : float
        Wall thickness [m].
    bottom_center : ndarray, shape (3,)
        Container bottom centre in the marker frame [m].
    axis : ndarray, shape (3,)
        Container axis in the marker frame (unit).
    """

    intrinsics: CameraIntrinsics
    marker2cam_left: NDArray[np.float64]
    marker2cam_right: NDArray[np.float64]
    marker_size: float = 0.039
    marker_id: int = 0
    radius: float = 0.049
    fill_height: float = 0.078
    container_height: float = 0.15
    wall_thickness: float = 0.002
    bottom_center: NDArray[np.float64] = field(
        default_factory=lambda: np.array([0.0, -0.012, -0.085])
    )
    axis: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))

    def container2marker(self) -> NDArray[np.float64]:
        """Container-frame-to-marker transform (z = axis, x = marker X made orthogonal)."""
        z = np.asarray(self.axis, float) / np.linalg.norm(self.axis)
        ref = np.array([1.0, 0.0, 0.0])
        if abs(ref @ z) > 0.9:
            ref = np.array([0.0, 0.0, 1.0])
        x = ref - (ref @ z) * z
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        T = np.eye(4)
        T[:3, :3] = np.stack([x, y, z], axis=1)
        T[:3, 3] = self.bottom_center
        return T


def default_rig(
    width: int = 640,
    height: int = 360,
    *,
    intrinsics_1080p: CameraIntrinsics | None = None,
    marker_size: float = 0.039,
    bottom_y: float = -0.012,
    camera_above_surface: float = 0.045,
) -> SyntheticRig:
    """Return a rig like the lab's: GoPro intrinsics scaled, cameras 90 deg apart.

    The cameras are level, about 0.21 m from the marker and 0.26 m from the container
    axis, 45 deg either side of the marker normal, 45 mm above the rest surface, looking
    at the container just below the surface (the lab's cameras sit 18-20 cm from the
    marker, 90 deg apart, level).
    """
    base = intrinsics_1080p or LAB_GOPRO_INTRINSICS_1080P
    intr = base.scaled(width, height)
    bottom = np.array([0.0, bottom_y, -0.085])
    h_surf = bottom[1] + 0.078
    axis_pt = np.array([0.0, h_surf - 0.012, bottom[2]])
    d = 0.26
    up = camera_above_surface
    c_l = np.array([-d * np.sqrt(0.5), h_surf + up, bottom[2] + d * np.sqrt(0.5)])
    c_r = np.array([d * np.sqrt(0.5), h_surf + up, bottom[2] + d * np.sqrt(0.5)])
    return SyntheticRig(
        intr,
        _look_at(c_l, axis_pt),
        _look_at(c_r, axis_pt),
        bottom_center=bottom,
        marker_size=marker_size,
    )


# ------------------------------------------------------------------ ray casting


def _marker_texture(marker_id: int, cells_px: int = 16) -> NDArray[np.float64]:
    """Marker image with a one-cell white quiet zone, values 0..1, (10c, 10c)."""
    cv2 = require("cv2", extra="vision", purpose="sloshlab.vision.synthetic")
    dic = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250)
    img = cv2.aruco.generateImageMarker(dic, marker_id, 8 * cells_px, borderBits=1)
    return np.pad(img, cells_px, constant_values=255).astype(np.float64) / 255.0


def _cyl_interval(
    o: NDArray[np.float64], d: NDArray[np.float64], r: float, z_max: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ray parameters [t0, t1] inside ``x^2 + y^2 <= r^2, 0 <= z <= z_max`` (t0 >= t1: miss)."""
    A = d[:, 0] ** 2 + d[:, 1] ** 2
    B = 2 * (o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1])
    C = o[:, 0] ** 2 + o[:, 1] ** 2 - r * r
    disc = B * B - 4 * A * C
    ok = (disc > 0) & (A > 1e-12)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    A_ = np.where(ok, A, 1.0)
    t0 = np.where(ok, (-B - sq) / (2 * A_), np.inf)
    t1 = np.where(ok, (-B + sq) / (2 * A_), -np.inf)
    # clip to the slab 0 <= z <= z_max
    dz = np.where(np.abs(d[:, 2]) < 1e-12, 1e-12, d[:, 2])
    ta = (0.0 - o[:, 2]) / dz
    tb = (z_max - o[:, 2]) / dz
    t0 = np.maximum(t0, np.minimum(ta, tb))
    t1 = np.minimum(t1, np.maximum(ta, tb))
    t0 = np.maximum(t0, 0.0)
    return t0, t1


@dataclass
class _CameraScene:
    static: NDArray[np.float64]  # (H, W, 3) rendered image without liquid
    pix: NDArray[np.int64]  # (n,) flat indices of the dynamic pixels
    base: NDArray[np.float64]  # (n, ss2, 3) colour behind the liquid, incl. wall
    p_in: NDArray[
        np.float64
    ]  # (n*ss2, 3) entry point into the inner cylinder (container)
    p_out: NDArray[np.float64]  # (n*ss2, 3) exit point
    ss2: int
    # shape="bessel": samples along each chord, (x B, y B, z) of each, (n*ss2, k) float32
    bessel: (
        tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]] | None
    ) = None


_BACKDROP = 228.0
_FLOOR = 150.0
#: Absorption of the dyed liquid per BGR channel [1/m] (blue dye: red absorbed most).
_ALPHA_LIQUID = np.array([10.0, 110.0, 280.0])
#: Absorption of the container wall per BGR channel [1/m].
_ALPHA_WALL = np.array([18.0, 16.0, 14.0])


_SCENE_CACHE: dict[bytes, _CameraScene] = {}


def _build_scene(
    rig: SyntheticRig, marker2cam: NDArray[np.float64], ss: int, max_slope: float = 0.5
) -> _CameraScene:
    key = b"".join(
        np.ascontiguousarray(v, dtype=np.float64).tobytes()
        for v in (
            rig.intrinsics.camera_matrix,
            rig.intrinsics.dist_coeffs,
            marker2cam,
            rig.bottom_center,
            rig.axis,
            [
                rig.intrinsics.width,
                rig.intrinsics.height,
                rig.marker_size,
                rig.marker_id,
                rig.radius,
                rig.fill_height,
                rig.container_height,
                rig.wall_thickness,
                ss,
                max_slope,
                rig.marker2cam_left.sum(),
                rig.marker2cam_right.sum(),
            ],
        )
    )
    if key not in _SCENE_CACHE:
        if len(_SCENE_CACHE) > 8:
            _SCENE_CACHE.clear()
        _SCENE_CACHE[key] = _build_scene_impl(rig, marker2cam, ss, max_slope)
    return _SCENE_CACHE[key]


def _build_scene_impl(
    rig: SyntheticRig, marker2cam: NDArray[np.float64], ss: int, max_slope: float
) -> _CameraScene:
    intr = rig.intrinsics
    W, H = intr.width, intr.height
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    uu, vv = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    # subsample layout: (H, W, ss*ss)
    su = (uu[..., None] + np.repeat(offs, ss)[None, None, :]).ravel()
    sv = (vv[..., None] + np.tile(offs, ss)[None, None, :]).ravel()
    rays_cam = intr.rays(np.stack([su, sv], axis=-1))
    cam2marker = np.linalg.inv(marker2cam)
    d_m = rays_cam @ cam2marker[:3, :3].T
    o_m = np.broadcast_to(cam2marker[:3, 3], d_m.shape)
    n = d_m.shape[0]
    color = np.full((n, 3), _BACKDROP)
    # soft backdrop shading (a lit white wall is not uniform)
    color *= (1.0 - 0.06 * (sv / H))[:, None]
    t_best = np.full(n, np.inf)
    # floor: plane through the container bottom, normal = axis
    c2m = rig.container2marker()
    m2c = np.linalg.inv(c2m)
    o_c = o_m @ m2c[:3, :3].T + m2c[:3, 3]
    d_c = d_m @ m2c[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = -o_c[:, 2] / d_c[:, 2]
    hit = (t_floor > 0) & np.isfinite(t_floor)
    # the base plate lies behind the marker card (z < 0 in the marker frame)
    hit &= (o_m[:, 2] + np.where(hit, t_floor, 0.0) * d_m[:, 2]) < 0
    color[hit] = _FLOOR
    t_best[hit] = t_floor[hit]
    # two white walls behind the container (the support's backdrop), each facing one
    # camera, 0.12 m behind the axis; a ray leaves the open corner through one of them
    axis_pt = c2m[:3, 3]
    for T_cam in (rig.marker2cam_left, rig.marker2cam_right):
        c_cam = -T_cam[:3, :3].T @ T_cam[:3, 3]
        nrm = c_cam - axis_pt
        nrm = nrm - (nrm @ c2m[:3, 2]) * c2m[:3, 2]
        nrm /= np.linalg.norm(nrm)
        q = axis_pt - 0.12 * nrm
        den = d_m @ nrm
        with np.errstate(divide="ignore", invalid="ignore"):
            t_w = ((q - o_m) @ nrm) / den
        hit = (den < 0) & (t_w > 0) & (t_w < t_best)
        color[hit] = _BACKDROP
        t_best[hit] = t_w[hit]
    # marker card in the plane z = 0 of the marker frame, facing +z
    tex = _marker_texture(rig.marker_id)
    half = rig.marker_size * 10 / 8 / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t_mk = -o_m[:, 2] / d_m[:, 2]
    p = o_m + t_mk[:, None] * d_m
    on = (
        (t_mk > 0)
        & (np.abs(p[:, 0]) < half)
        & (np.abs(p[:, 1]) < half)
        & (t_mk < t_best)
    )
    ti = (
        ((half - p[on, 1]) / (2 * half) * tex.shape[0])
        .astype(int)
        .clip(0, tex.shape[0] - 1)
    )
    tj = (
        ((p[on, 0] + half) / (2 * half) * tex.shape[1])
        .astype(int)
        .clip(0, tex.shape[1] - 1)
    )
    color[on] = (15.0 + 220.0 * tex[ti, tj])[:, None]
    t_best[on] = t_mk[on]
    # container: outer and inner cylinders in the container frame
    t0o, t1o = _cyl_interval(
        o_c, d_c, rig.radius + rig.wall_thickness, rig.container_height
    )
    t0i, t1i = _cyl_interval(o_c, d_c, rig.radius, rig.container_height)
    hit_o = (t1o > t0o) & (t0o < t_best)
    wall = np.where(hit_o, (t1o - t0o) - np.maximum(t1i - t0i, 0.0), 0.0)
    color = color * np.exp(-wall[:, None] * _ALPHA_WALL[None, :])
    ss2 = ss * ss
    inside = hit_o & (t1i > t0i)
    t0 = np.where(inside, t0i, 0.0)
    t1 = np.where(inside, t1i, 0.0)
    z_in = o_c[:, 2] + t0 * d_c[:, 2]
    z_out = o_c[:, 2] + t1 * d_c[:, 2]
    # the surface stays within h0 +- R * max_slope inside the cylinder: chords entirely
    # below that band are always full of liquid, chords above it never hold any
    band = rig.radius * max_slope + 1e-3
    below = inside & (np.maximum(z_in, z_out) < rig.fill_height - band)
    seg_len = np.where(inside, t1 - t0, 0.0)
    color[below] *= np.exp(-seg_len[below, None] * _ALPHA_LIQUID[None, :])
    dyn = inside & ~below & (np.minimum(z_in, z_out) <= rig.fill_height + band)
    dyn_pix = np.flatnonzero(dyn.reshape(H * W, ss2).any(axis=1))
    static = color.reshape(H, W, ss2, 3).mean(axis=2)
    sel = (dyn_pix[:, None] * ss2 + np.arange(ss2)[None, :]).ravel()
    keep = dyn[sel]
    t0s, t1s = np.where(keep, t0[sel], 0.0), np.where(keep, t1[sel], 0.0)
    p_in = o_c[sel] + t0s[:, None] * d_c[sel]
    p_out = o_c[sel] + t1s[:, None] * d_c[sel]
    base = color[sel].reshape(-1, ss2, 3)
    return _CameraScene(static, dyn_pix, base, p_in, p_out, ss2)


#: XI_11, the first zero of J1' (the first antisymmetric mode's radial wavenumber).
_XI_11 = 1.8411837813406593
#: Chord samples of the Bessel surface's path in the liquid (piecewise linear between).
_BESSEL_SAMPLES = 33


def _below_fraction(
    gi: NDArray[np.float64], go: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Fraction of a segment below the surface, from ``g = z - surface`` at its ends."""
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = gi / (gi - go)  # fraction of the segment where the surface is crossed
    frac = np.where(
        (gi <= 0) & (go <= 0),
        1.0,
        np.where((gi > 0) & (go > 0), 0.0, np.where(gi <= 0, cross, 1.0 - cross)),
    )
    return np.asarray(np.clip(np.nan_to_num(frac), 0.0, 1.0), dtype=np.float64)


def _bessel_samples(
    scene: _CameraScene, radius: float
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """``(x B(r), y B(r), z)`` at ``_BESSEL_SAMPLES`` points along each chord (cached)."""
    if scene.bessel is None:
        from scipy.special import j1

        s = np.linspace(0.0, 1.0, _BESSEL_SAMPLES, dtype=np.float32)
        pi, po = scene.p_in.astype(np.float32), scene.p_out.astype(np.float32)
        p = pi[:, None, :] + s[None, :, None] * (po - pi)[:, None, :]
        rho = np.hypot(p[..., 0], p[..., 1]) / radius
        with np.errstate(invalid="ignore", divide="ignore"):
            shape = np.where(
                rho > 1e-6,
                j1(_XI_11 * rho) / (np.maximum(rho, 1e-6) * j1(_XI_11)),
                _XI_11 / (2.0 * j1(_XI_11)),
            ).astype(np.float32)
        scene.bessel = (p[..., 0] * shape, p[..., 1] * shape, p[..., 2])
    return scene.bessel


def _render(
    scene: _CameraScene,
    rig: SyntheticRig,
    slopes: tuple[float, float],
    shape: Literal["plane", "bessel"] = "plane",
) -> NDArray[np.float64]:
    a, b = slopes
    h0 = rig.fill_height
    seg = np.linalg.norm(scene.p_out - scene.p_in, axis=1)
    if shape == "bessel":
        xb, yb, zb = _bessel_samples(scene, rig.radius)
        g = (zb - np.float32(h0) - np.float32(a) * xb - np.float32(b) * yb).astype(
            np.float64
        )
        frac = _below_fraction(g[:, :-1], g[:, 1:]).mean(axis=1)
    else:
        gi = scene.p_in[:, 2] - h0 - a * scene.p_in[:, 0] - b * scene.p_in[:, 1]
        go = scene.p_out[:, 2] - h0 - a * scene.p_out[:, 0] - b * scene.p_out[:, 1]
        frac = _below_fraction(gi, go)
    L = seg * frac
    col = scene.base * np.exp(
        -L.reshape(-1, scene.ss2, 1) * _ALPHA_LIQUID[None, None, :]
    )
    img = scene.static.copy()
    img.reshape(-1, 3)[scene.pix] = col.mean(axis=1)
    return img


# ------------------------------------------------------------------------ audio


def _audio_scene(
    duration: float, fs: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    from scipy import signal

    n = int(duration * fs)
    t = np.arange(n) / fs
    room = signal.lfilter([1.0], [1.0, -0.95], rng.standard_normal(n)) * 0.01
    f_hum = rng.uniform(70.0, 130.0) + 30.0 * t / max(duration, 1e-9)
    hum = 0.05 * np.sin(2 * np.pi * np.cumsum(f_hum) / fs + rng.uniform(0, 2 * np.pi))
    claps = np.zeros(n)
    for tc in rng.uniform(0.3, duration - 0.3, size=max(2, int(duration / 1.5))):
        k = int(tc * fs)
        m = min(n - k, int(0.08 * fs))
        claps[k : k + m] += (
            0.6 * rng.standard_normal(m) * np.exp(-np.arange(m) / (0.01 * fs))
        )
    return np.asarray(room + hum + claps, dtype=np.float64)


@dataclass(frozen=True)
class SyntheticExperiment:
    """What :func:`write_synthetic_experiment` wrote, with the ground truth.

    Attributes
    ----------
    directory : Path
        The experiment folder (``left.mp4``, ``right.mp4``, ``left.yaml``,
        ``right.yaml``, ``setup.yaml``).
    rig : SyntheticRig
        The geometry used.
    offset : float
        True ``t_left - t_right`` [s].
    t_left : ndarray, shape (n,)
        Left frame times (file timeline = master time) [s].
    t_right : ndarray, shape (m,)
        Right frame times on the right file's timeline [s].
    motion : SurfaceMotion
        The surface motion (evaluate ``eta`` at any master time).
    fps : Fraction
        Frame rate.
    """

    directory: Path
    rig: SyntheticRig
    offset: float
    t_left: NDArray[np.float64]
    t_right: NDArray[np.float64]
    motion: SurfaceMotion
    fps: Fraction

    def eta(self, t_master: npt.ArrayLike) -> NDArray[np.float64]:
        """Return the true peak height above rest [m] at master times (n,) [s]."""
        s = self.motion.slopes(t_master)
        return self.rig.radius * np.hypot(s[:, 0], s[:, 1])

    def slopes(self, t_master: npt.ArrayLike) -> NDArray[np.float64]:
        """Return the true surface slopes ``(a, b)``, shape (n, 2), in the container frame."""
        return self.motion.slopes(t_master)


def _write_video(
    path: Path,
    frames: Callable[[int], NDArray[np.uint8]],
    n_frames: int,
    fps: Fraction,
    audio: NDArray[np.float64],
    fs: int,
    *,
    size: tuple[int, int],
    crf: int,
    skip: frozenset[int] = frozenset(),
    with_audio: bool = True,
) -> None:
    av = require("av", extra="vision", purpose="sloshlab.vision.synthetic")
    W, H = size
    with av.open(str(path), "w") as out:
        vs = out.add_stream("libx264", rate=fps)
        vs.width, vs.height, vs.pix_fmt = W, H, "yuv420p"
        vs.options = {"crf": str(crf), "preset": "veryfast", "g": "30", "bf": "2"}
        vs.codec_context.time_base = 1 / fps
        ast = None
        if with_audio:
            ast = out.add_stream("aac", rate=fs, layout="mono")
        a_pos = 0
        chunk = 1024
        for k in range(n_frames):
            if k not in skip:
                frame = av.VideoFrame.from_ndarray(frames(k), format="bgr24")
                frame.pts = k
                frame.time_base = 1 / fps
                for pkt in vs.encode(frame):
                    out.mux(pkt)
            if ast is not None:
                until = min(audio.size, int((k + 1) / fps * fs))
                while a_pos + chunk <= until:
                    _mux_audio(av, out, ast, audio[a_pos : a_pos + chunk], a_pos, fs)
                    a_pos += chunk
        for pkt in vs.encode(None):
            out.mux(pkt)
        if ast is not None:
            while a_pos < audio.size:
                _mux_audio(av, out, ast, audio[a_pos : a_pos + chunk], a_pos, fs)
                a_pos += chunk
            for pkt in ast.encode(None):
                out.mux(pkt)


def _mux_audio(
    av: Any, out: Any, ast: Any, x: NDArray[np.float64], pos: int, fs: int
) -> None:
    fr = av.AudioFrame.from_ndarray(
        x.astype(np.float32)[None, :], format="fltp", layout="mono"
    )
    fr.sample_rate = fs
    fr.pts = pos
    fr.time_base = Fraction(1, fs)
    for pkt in ast.encode(fr):
        out.mux(pkt)


def write_synthetic_experiment(
    directory: str | Path,
    *,
    rig: SyntheticRig | None = None,
    duration: float = 4.0,
    fps: Fraction = Fraction(60000, 1001),
    offset: float = 0.2373,
    motion: SurfaceMotion | None = None,
    lighting_ramp: tuple[float, float, float] | None = None,
    noise: float = 2.0,
    supersampling: int = 2,
    crf: int = 16,
    seed: int = 0,
    audio: bool = True,
    drop_right_frames: tuple[int, ...] = (),
    right_audio_seed: int | None = None,
    write_setup: bool = True,
) -> SyntheticExperiment:
    """Render and write a synthetic two-camera experiment.

    Parameters
    ----------
    directory : str or Path
        Output folder (created).
    rig : SyntheticRig, optional
        Geometry; :func:`default_rig` (640x360) by default.
    duration : float
        Length of each video [s].
    fps : Fraction
        Frame rate (default 60000/1001, as GoPro "60 fps").
    offset : float
        Right camera start delay, ``t_left - t_right`` [s].
    motion : SurfaceMotion, optional
        Surface motion (default :class:`SurfaceMotion`).
    lighting_ramp : tuple of float, optional
        Final BGR gain of the light; the gain ramps linearly from 1 at the motion start
        to this value at the end of the video.
    noise : float
        Sensor noise standard deviation [grey levels].
    supersampling : int
        Rays per pixel side for anti-aliasing.
    crf : int
        x264 constant rate factor.
    seed : int
        Random seed (noise, audio).
    audio : bool
        Write audio tracks.
    drop_right_frames : tuple of int
        Right-camera frame indices to leave out (a camera dropping frames).
    right_audio_seed : int, optional
        If given, the right camera hears an unrelated audio scene (sync must refuse).
    write_setup : bool
        Write ``setup.yaml`` and the intrinsics files.
    """
    yaml = require("yaml", extra="vision", purpose="sloshlab.vision.synthetic")
    rig = rig or default_rig()
    motion = motion or SurfaceMotion()
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    W, H = rig.intrinsics.width, rig.intrinsics.height
    n = int(np.floor(duration * fps))
    period = 1 / float(fps)
    t_frames = np.arange(n) * period
    noise_pool = [
        rng.normal(0.0, noise, (H, W, 3)).astype(np.float32) for _ in range(8)
    ]

    fs = 48000
    master = _audio_scene(duration + offset + 1.0, fs, rng)

    def gain(t_master: float) -> NDArray[np.float64]:
        if lighting_ramp is None or t_master <= motion.t_start:
            return np.ones(3)
        r = min(1.0, (t_master - motion.t_start) / max(duration - motion.t_start, 1e-9))
        return 1.0 + r * (np.asarray(lighting_ramp, float) - 1.0)

    for name, T, t_shift, mic_gain, lp in (
        ("left", rig.marker2cam_left, 0.0, 0.8, None),
        ("right", rig.marker2cam_right, offset, 0.55, 0.35),
    ):
        smax = 1.3 * float(np.hypot(*motion.amplitude)) + 0.03
        scene = _build_scene(rig, T, supersampling, smax)

        def frame(
            k: int, scene: _CameraScene = scene, t_shift: float = t_shift
        ) -> NDArray[np.uint8]:
            tm = t_frames[k] + t_shift
            s = motion.slopes([tm])[0]
            img = (
                _render(scene, rig, (float(s[0]), float(s[1])), motion.shape)
                * gain(tm)[None, None, :]
            )
            img += noise_pool[int(rng.integers(len(noise_pool)))]
            return np.asarray(np.clip(img + 0.5, 0, 255), dtype=np.uint8)

        i0 = int(round(t_shift * fs))  # the audio offset is rounded to 1/48000 s
        src = master
        if name == "right" and right_audio_seed is not None:
            src = _audio_scene(
                duration + offset + 1.0, fs, np.random.default_rng(right_audio_seed)
            )
        track = mic_gain * src[i0 : i0 + int(duration * fs) + fs // 2]
        if lp is not None:
            from scipy import signal

            bb, aa = signal.butter(2, lp)
            track = signal.lfilter(bb, aa, track)
        track = track + 0.004 * rng.standard_normal(track.size)
        skip = frozenset(drop_right_frames) if name == "right" else frozenset()
        _write_video(
            out / f"{name}.mp4",
            frame,
            n,
            fps,
            track,
            fs,
            size=(W, H),
            crf=crf,
            skip=skip,
            with_audio=audio,
        )
        if write_setup:
            write_intrinsics(out / f"{name}.yaml", rig.intrinsics)
    if write_setup:
        setup = {
            "marker": {
                "dictionary": "DICT_6X6_250",
                "id": rig.marker_id,
                "size_m": rig.marker_size,
            },
            "container": {
                "radius_m": rig.radius,
                "fill_height_m": rig.fill_height,
                "bottom_center_in_marker_m": [float(v) for v in rig.bottom_center],
                "axis_in_marker": [float(v) for v in rig.axis],
            },
            "cameras": {
                "left": {"video": "left.mp4", "intrinsics": "left.yaml"},
                "right": {"video": "right.mp4", "intrinsics": "right.yaml"},
            },
        }
        (out / "setup.yaml").write_text(yaml.safe_dump(setup, sort_keys=False))
    t_right = (
        np.delete(t_frames, list(drop_right_frames)) if drop_right_frames else t_frames
    )
    return SyntheticExperiment(
        out,
        rig,
        offset,
        np.asarray(t_frames, np.float64),
        np.asarray(t_right, np.float64),
        motion,
        fps,
    )


def render_marker_view(
    intr: CameraIntrinsics,
    marker2cam: npt.ArrayLike,
    *,
    marker_size: float,
    marker_id: int = 0,
    supersampling: int = 3,
    noise: float = 0.0,
    seed: int = 0,
) -> NDArray[np.uint8]:
    """Render a grey image of a marker card (with its quiet zone) on a grey backdrop.

    For pose tests: the image of the marker at a known pose through a known lens.
    """
    rig = SyntheticRig(
        intr,
        np.asarray(marker2cam, float),
        np.asarray(marker2cam, float),
        marker_size=marker_size,
        marker_id=marker_id,
        bottom_center=np.array([0.0, -10.0, -10.0]),  # container out of view
    )
    scene = _build_scene(rig, rig.marker2cam_left, supersampling)
    img = scene.static.mean(axis=2)
    if noise > 0:
        img = img + np.random.default_rng(seed).normal(0, noise, img.shape)
    return np.asarray(np.clip(img + 0.5, 0, 255), dtype=np.uint8)
