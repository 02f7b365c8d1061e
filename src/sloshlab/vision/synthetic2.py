"""A second, independent synthetic two-camera generator: a physically based ray caster.

Written without the code of :mod:`sloshlab.vision.synthetic` (its own lens model, scene,
lighting, surface and writer), so that the measurement is not tuned to one image source.
It shares only the public file formats that ``sloshlab measure`` reads: ``setup.yaml``,
the OpenCV intrinsics YAML and H.264 MP4 files.

How to use
----------
::

    from sloshlab.vision.synthetic2 import CameraPlacement, render_experiment
    from sloshlab.vision.measure import measure_experiment

    exp = render_experiment("out/nominal", resolution=(640, 360), duration=2.0)
    m = measure_experiment(exp.directory)
    err = m.eta - exp.eta(m.t)          # the ground truth at the left frame times [m]

``exp.directory`` also holds ``truth.csv`` (``t,eta,...``, SI units, left-camera frame
times). Options:

* ``camera_height=0.06`` (both cameras, above the table the container stands on; the
  rest surface is at 0.072 m), ``yaw`` between them, or full placements
  ``left=CameraPlacement(height=..., distance=..., azimuth=...)`` and ``right=...``;
* ``dye=Dye().scaled(3.0)`` (a higher concentration);
* ``lighting=Lighting(ramp_gain=0.65, ramp_temperature=3500.0)`` (brightness and colour
  temperature drift over the take), ``Lighting(table_albedo=(0.8, 0.8, 0.8))``;
* ``sloshing=BesselSloshing(amplitude1=0.003, amplitude2=0.0004)`` (small amplitude),
  ``BesselSloshing(planar=True)`` (the same wall motion as a plane, a cross-check);
* ``resolution=(1920, 1080)``, ``bitrate`` [bit/s], ``sensor=Sensor(blur_samples=4)``.

``python benchmarks/vision_generators.py`` measures the standard cases and prints a table.

The scene (world frame: z up, the container's bottom centre at the origin, the cameras on
the -y side)
------------------------------------------------------------------------------------------
* **Container**: a thin glass cylinder (inner radius ``R``, wall ``w``) standing on a
  table. Refraction at the wall is neglected (a 1.5 mm wall shifts a ray by less than
  0.5 mm); refraction at the free surface and at the glass-liquid interface is also
  neglected. The wall's own appearance is modelled: Fresnel reflection (Schlick,
  n = 1.5) of the environment (a soft-box highlight) on the outer surface, where the
  silhouettes become bright at grazing incidence, and a slight glass absorption.
* **Liquid**: a dyed liquid with Beer-Lambert absorption per colour channel,
  ``T_c = exp(-alpha_c L)`` along each ray's path ``L`` through the liquid (found by
  sampling the ray against the curved free surface and interpolating the crossings).
* **Free surface**: ``z = h0 + sum_i A_i(t) J1(xi_i r/R)/J1(xi_i) cos(theta - theta_i(t))``,
  the first two antisymmetric (m = 1) Bessel modes, xi = 1.8412 and 5.3314, with their
  own frequencies (the linear dispersion relation), a smooth start, decay and a slowly
  rotating nodal diameter. At the wall both modes are ``A_i cos(theta - theta_i)``, so the
  contact line is a cosine in theta and its peak over rest -- the quantity
  :func:`sloshlab.vision.measure.measure_experiment` calls eta -- is
  ``|A_1 e^{i theta_1} + A_2 e^{i theta_2}|`` exactly.
* **Lighting**: a back-lit panel behind the container (an emissive area light whose
  radiance falls off from its centre), a front soft-box (a 3x3-point area light with
  cosine emission and inverse-square falloff) lighting the table and the marker card,
  dim room light, a vignette ``cos(angle)^k``, a lamp colour temperature (Planck's law at
  three wavelengths, against a camera white balance fixed at 5600 K) and an optional
  ramp over the take (brightness and colour temperature drift linearly).
* **Marker**: an ArUco marker (OpenCV's dictionary, generated here) on a white card in
  front of the container, tilted back, lit by the soft-box.
* **Cameras**: an OpenCV pinhole lens with Brown-Conrady distortion, projected and
  inverted here (not through :class:`~sloshlab.vision.cameras.CameraIntrinsics`), placed
  by height, distance and azimuth; each frame averages ``blur_samples`` sub-frame
  renders over the exposure (``shutter`` times the frame period, centred on the frame
  time: motion blur), then shot and read noise in electrons, sRGB encoding, 8 bit,
  and H.264 (libx264 through PyAV) at a fixed GoPro-like bitrate.

The right camera starts ``offset`` seconds after the left; the offset is written to
``setup.yaml`` (``sync.offset_s``), so no audio track is needed or written.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import ConfigError

__all__ = [
    "XI_11",
    "XI_12",
    "BesselSloshing",
    "CameraPlacement",
    "Container",
    "Dye",
    "Experiment2",
    "Lens",
    "Lighting",
    "Sensor",
    "render_experiment",
    "srgb_encode",
]

#: First two zeros of J1' (the m = 1 modes of a cylinder with a vertical wall).
XI_11 = 1.8411837813406593
XI_12 = 5.331442773525032
_G = 9.80665


def _j1(x: NDArray[np.float64]) -> NDArray[np.float64]:
    from scipy import special

    return np.asarray(special.j1(x), dtype=np.float64)


# ---------------------------------------------------------------------------- lens


@dataclass(frozen=True)
class Lens:
    """Pinhole lens with OpenCV's 5-coefficient Brown-Conrady distortion.

    Parameters
    ----------
    fx, fy, cx, cy : float
        Focal lengths and principal point [px] (0-based pixel centres).
    width, height : int
        Image size [px].
    dist : tuple of float
        ``(k1, k2, p1, p2, k3)``.
    """

    fx: float = 960.0
    fy: float = 958.0
    cx: float = 957.3
    cy: float = 541.6
    width: int = 1920
    height: int = 1080
    dist: tuple[float, float, float, float, float] = (
        -0.042,
        0.011,
        0.0004,
        -0.0003,
        0.0,
    )

    def scaled(self, width: int, height: int) -> Lens:
        """Return the same lens at another resolution (pixel centres ``u' = (u + .5) s - .5``)."""
        sx, sy = width / self.width, height / self.height
        return replace(
            self,
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
            width=width,
            height=height,
        )

    def _distort(
        self, x: NDArray[np.float64], y: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        k1, k2, p1, p2, k3 = self.dist
        r2 = x * x + y * y
        rad = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return xd, yd

    def project(self, points_cam: npt.ArrayLike) -> NDArray[np.float64]:
        """Pixels ``(..., 2)`` [px] of camera-frame points ``(..., 3)`` [m] (z > 0)."""
        p = np.asarray(points_cam, dtype=np.float64)
        xd, yd = self._distort(p[..., 0] / p[..., 2], p[..., 1] / p[..., 2])
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=-1)

    def rays(self, pixels: npt.ArrayLike) -> NDArray[np.float64]:
        """Return unit ray directions ``(..., 3)`` in the camera frame for pixels ``(..., 2)``.

        The distortion is inverted by fixed-point iteration (to 1e-13 in
        normalised coordinates).
        """
        uv = np.asarray(pixels, dtype=np.float64)
        xd = (uv[..., 0] - self.cx) / self.fx
        yd = (uv[..., 1] - self.cy) / self.fy
        x, y = xd.copy(), yd.copy()
        for _ in range(50):
            ex, ey = self._distort(x, y)
            x, y = x - (ex - xd), y - (ey - yd)
            if (
                max(np.abs(ex - xd).max(initial=0), np.abs(ey - yd).max(initial=0))
                < 1e-13
            ):
                break
        d = np.stack([x, y, np.ones_like(x)], axis=-1)
        return np.asarray(d / np.linalg.norm(d, axis=-1, keepdims=True))

    def camera_matrix(self) -> NDArray[np.float64]:
        """``K`` (3, 3) [px]."""
        return np.array(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
        )


# -------------------------------------------------------------------------- scene


@dataclass(frozen=True)
class Container:
    """Glass cylinder on the table (lengths in m).

    Parameters
    ----------
    radius : float
        Inner radius ``R`` [m].
    fill_height : float
        Rest liquid depth ``h0`` [m].
    wall : float
        Glass wall thickness [m].
    height : float
        Wall height [m].
    """

    radius: float = 0.045
    fill_height: float = 0.072
    wall: float = 0.0015
    height: float = 0.16

    def frequencies(self) -> tuple[float, float]:
        """Natural frequencies of the (1, 1) and (1, 2) modes [Hz] (linear theory)."""
        out = []
        for xi in (XI_11, XI_12):
            k = xi / self.radius
            out.append(
                math.sqrt(_G * k * math.tanh(k * self.fill_height)) / (2 * math.pi)
            )
        return out[0], out[1]


@dataclass(frozen=True)
class Dye:
    """Beer-Lambert absorption coefficients of the dyed liquid per channel.

    Parameters
    ----------
    absorption : tuple of float
        ``(alpha_R, alpha_G, alpha_B)`` [1/m] (a cyan-blue dye: red absorbed most).
    """

    absorption: tuple[float, float, float] = (150.0, 42.0, 7.0)

    def scaled(self, concentration: float) -> Dye:
        """Return the dye at ``concentration`` times this concentration (alpha scales)."""
        return Dye(tuple(concentration * a for a in self.absorption))  # type: ignore[arg-type]


@dataclass(frozen=True)
class Lighting:
    """Light sources (radiances relative to the sensor's full well at exposure 1).

    Parameters
    ----------
    backlight : float
        Peak radiance of the back panel [-].
    backlight_falloff : float
        Gaussian width of the panel's radiance falloff from its centre [m].
    backlight_floor : float
        Panel radiance far from its centre, as a fraction of the peak [-].
    front : float
        Intensity of the front soft-box [-, m^2 per unit irradiance].
    room : float
        Radiance of everything else [-].
    temperature : float
        Lamp colour temperature at the start [K] (camera white balance 5600 K).
    ramp_gain : float
        Brightness at the end of the take relative to the start [-] (1: no ramp).
    ramp_temperature : float or None
        Colour temperature at the end of the take [K] (None: constant).
    vignette : float
        Exponent ``k`` of the ``cos(angle)^k`` vignette [-].
    table_albedo : tuple of float
        Diffuse RGB reflectance of the table the container stands on (seen behind the
        liquid by high cameras) [-].
    """

    backlight: float = 0.78
    backlight_falloff: float = 0.16
    backlight_floor: float = 0.55
    front: float = 0.5
    room: float = 0.03
    temperature: float = 5000.0
    ramp_gain: float = 1.0
    ramp_temperature: float | None = None
    vignette: float = 2.5
    table_albedo: tuple[float, float, float] = (0.40, 0.36, 0.31)


@dataclass(frozen=True)
class Sensor:
    """Camera sensor and exposure.

    Parameters
    ----------
    full_well : float
        Electrons at a linear value of 1 [e-].
    read_noise : float
        Read noise [e-].
    shutter : float
        Exposure time as a fraction of the frame period [-] (0.5: 180 deg shutter).
    blur_samples : int
        Sub-frame renders averaged over the exposure (1: no motion blur).
    """

    full_well: float = 4500.0
    read_noise: float = 3.0
    shutter: float = 0.5
    blur_samples: int = 3


@dataclass(frozen=True)
class BesselSloshing:
    """Free surface: the first two m = 1 Bessel modes, rotating nodal diameter.

    ``A_i(t) = a_i E(s) sin(2 pi f_i s + phi_i)``, ``s = t - t_start``,
    ``E(s) = (1 - exp(-(s/rise)^2)) exp(-s/decay)`` for ``s > 0`` (a smooth start, no jump),
    ``theta_i(t) = theta0_i + rotation s``. The frequencies are the container's (linear
    dispersion relation) unless given.

    Parameters
    ----------
    amplitude1, amplitude2 : float
        Wall amplitudes of modes (1, 1) and (1, 2) [m].
    t_start : float
        Start of the motion [s] (the surface is at rest before).
    rise, decay : float
        Rise and decay times of the envelope [s].
    rotation : float
        Rotation rate of the nodal diameters [rad/s].
    theta0 : tuple of float
        Initial direction of each mode's crest [rad] (container frame, from +x).
    phase2 : float
        Phase of mode 2 [rad].
    frequencies : tuple of float or None
        ``(f1, f2)`` [Hz]; default :meth:`Container.frequencies`.
    planar : bool
        Replace both mode shapes by the plane ``r/R`` (same wall motion, same eta): the
        free surface of the first generator, for a cross-check.
    """

    amplitude1: float = 0.018
    amplitude2: float = 0.0025
    t_start: float = 0.55
    rise: float = 0.12
    decay: float = 2.5
    rotation: float = 0.5
    theta0: tuple[float, float] = (0.6, 1.4)
    phase2: float = 0.7
    frequencies: tuple[float, float] | None = None
    planar: bool = False

    def max_height(self) -> float:
        """Bound on ``|eta|`` anywhere on the surface [m] (|J1(xi12 r)/J1(xi12)| <= 1.69)."""
        return abs(self.amplitude1) + (1.0 if self.planar else 1.69) * abs(
            self.amplitude2
        )

    def coefficients(
        self, t: npt.ArrayLike, container: Container
    ) -> NDArray[np.float64]:
        """``(C_1, S_1, C_2, S_2) = A_i (cos theta_i, sin theta_i)``, shape (n, 4) [m]."""
        f = self.frequencies or container.frequencies()
        s = np.atleast_1d(np.asarray(t, dtype=np.float64)) - self.t_start
        sp = np.maximum(s, 0.0)
        env = np.where(
            s > 0,
            (1 - np.exp(-((sp / self.rise) ** 2))) * np.exp(-sp / self.decay),
            0.0,
        )
        out = np.empty((s.size, 4))
        for i, (a, ph) in enumerate(
            ((self.amplitude1, 0.0), (self.amplitude2, self.phase2))
        ):
            amp = a * env * np.sin(2 * np.pi * f[i] * sp + ph)
            th = self.theta0[i] + self.rotation * sp
            out[:, 2 * i] = amp * np.cos(th)
            out[:, 2 * i + 1] = amp * np.sin(th)
        return out

    def wall_eta(self, t: npt.ArrayLike, container: Container) -> NDArray[np.float64]:
        """Peak of the contact line over the wall above rest, eta(t) (n,) [m]."""
        c = self.coefficients(t, container)
        return np.asarray(np.hypot(c[:, 0] + c[:, 2], c[:, 1] + c[:, 3]))

    def height(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        t: float,
        container: Container,
    ) -> NDArray[np.float64]:
        """Surface elevation above rest at ``(x, y)`` [m] (container frame), time ``t`` [s]."""
        c = self.coefficients([t], container)[0]
        xa, ya = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        r = np.hypot(xa, ya)
        R = container.radius
        out = np.zeros(np.broadcast(xa, ya).shape)
        for i, xi in enumerate((XI_11, XI_12)):
            with np.errstate(invalid="ignore", divide="ignore"):
                g = np.where(r > 0, _j1(xi * r / R) / (r / R), xi / 2) / _j1(
                    np.array(xi)
                )
            if self.planar:
                g = np.ones_like(r)
            out = out + g * (c[2 * i] * xa + c[2 * i + 1] * ya) / R
        return out


@dataclass(frozen=True)
class CameraPlacement:
    """Where a camera stands (world frame: z up, container bottom centre at the origin).

    Parameters
    ----------
    height : float
        Height of the optical centre above the table [m].
    distance : float
        Horizontal distance from the container axis [m].
    azimuth : float
        Direction from the axis, measured from -y towards +x [rad]; 0 is straight in
        front of the marker.
    look_height : float or None
        Height of the point on the axis the camera looks at [m]; default the rest level
        minus 5 mm.
    """

    height: float = 0.115
    distance: float = 0.27
    azimuth: float = 0.0
    look_height: float | None = None

    def cam2world(self, container: Container) -> NDArray[np.float64]:
        """Camera-to-world transform (4, 4): level camera (image x horizontal, y down)."""
        c = np.array(
            [
                self.distance * math.sin(self.azimuth),
                -self.distance * math.cos(self.azimuth),
                self.height,
            ]
        )
        look = (
            container.fill_height - 0.005
            if self.look_height is None
            else self.look_height
        )
        z = np.array([0.0, 0.0, look]) - c
        z /= np.linalg.norm(z)
        x = np.cross(z, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        T = np.eye(4)
        T[:3, :3] = np.stack([x, y, z], axis=1)
        T[:3, 3] = c
        return T


@dataclass(frozen=True)
class MarkerCard:
    """ArUco marker on a white card in front of the container.

    Parameters
    ----------
    dictionary : str
        OpenCV dictionary name.
    marker_id : int
        Marker id.
    size : float
        Side of the black square [m].
    center : tuple of float
        Card centre in the world frame [m].
    tilt : float
        Tilt of the card back from vertical [rad].
    """

    dictionary: str = "DICT_4X4_50"
    marker_id: int = 7
    size: float = 0.039
    center: tuple[float, float, float] = (0.0, -0.085, 0.026)
    tilt: float = 0.26

    def marker2world(self) -> NDArray[np.float64]:
        """Marker frame (x right, y up the card, z towards the cameras) to world (4, 4)."""
        sb, cb = math.sin(self.tilt), math.cos(self.tilt)
        T = np.eye(4)
        T[:3, 0] = [1.0, 0.0, 0.0]
        T[:3, 1] = [0.0, sb, cb]
        T[:3, 2] = [0.0, -cb, sb]
        T[:3, 3] = self.center
        return T


# ------------------------------------------------------------------- ray algebra


def _cylinder(
    o: NDArray[np.float64], d: NDArray[np.float64], r: float, z_top: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Return the ray parameters ``[t0, t1]`` inside a closed cylinder.

    The cylinder is ``x^2 + y^2 <= r^2, 0 <= z <= z_top``; the third array says whether
    the ray enters through the side surface (``t0 >= t1``: a miss).
    """
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1]
    c = o[:, 0] ** 2 + o[:, 1] ** 2 - r * r
    disc = b * b - a * c
    ok = (disc > 0) & (a > 1e-15)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    a_ = np.where(ok, a, 1.0)
    s0 = np.where(ok, (-b - sq) / a_, np.inf)
    s1 = np.where(ok, (-b + sq) / a_, -np.inf)
    dz = np.where(np.abs(d[:, 2]) < 1e-15, 1e-15, d[:, 2])
    za, zb = -o[:, 2] / dz, (z_top - o[:, 2]) / dz
    zlo, zhi = np.minimum(za, zb), np.maximum(za, zb)
    t0 = np.maximum(np.maximum(s0, zlo), 0.0)
    t1 = np.minimum(s1, zhi)
    side = s0 >= zlo
    return t0, t1, side


def _planck_rgb(temperature: float) -> NDArray[np.float64]:
    """Lamp colour at ``temperature`` [K], white-balanced at 5600 K, unit luma."""
    lam = np.array([600e-9, 540e-9, 460e-9])
    c2 = 1.4387769e-2

    def b(tk: float) -> NDArray[np.float64]:
        return np.asarray(1.0 / (lam**5 * (np.exp(c2 / (lam * tk)) - 1.0)))

    w = b(temperature) / b(5600.0)
    return np.asarray(w / (0.2126 * w[0] + 0.7152 * w[1] + 0.0722 * w[2]))


def srgb_encode(linear: npt.ArrayLike) -> NDArray[np.float64]:
    """Encode linear values in [0, 1] with the sRGB transfer function (IEC 61966-2-1)."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.asarray(
        np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
    )


@njit(cache=True, fastmath=True)
def _gap(
    x: float,
    y: float,
    z: float,
    c: NDArray[np.float64],
    table: NDArray[np.float64],
    radius: float,
    h0: float,
) -> float:  # pragma: no cover - compiled
    # z minus the surface height at (x, y); c = (C1, S1, C2, S2) / R
    n_tab = table.shape[1] - 1
    q = math.sqrt(x * x + y * y) / radius * n_tab
    i0 = min(int(q), n_tab - 1)
    w = min(q - i0, 1.0)
    g1 = table[0, i0] + w * (table[0, i0 + 1] - table[0, i0])
    g2 = table[1, i0] + w * (table[1, i0 + 1] - table[1, i0])
    return float(z - h0 - g1 * (c[0] * x + c[1] * y) - g2 * (c[2] * x + c[3] * y))


@njit(cache=True, fastmath=True)
def _band_radiance(
    p0: NDArray[np.float32],
    p1: NDArray[np.float32],
    k: NDArray[np.float32],
    f: NDArray[np.float32],
    coef: NDArray[np.float64],
    alpha: NDArray[np.float64],
    table: NDArray[np.float64],
    radius: float,
    h0: float,
    step: float,
    out: NDArray[np.float32],
) -> None:  # pragma: no cover - compiled
    # Per ray and sub-frame j: L_j = length of p0->p1 below the surface
    # z = h0 + sum_i g_i(r/R) (C_ij x + S_ij y)/R, g_i(rho) = J1(xi_i rho)/(rho J1(xi_i))
    # tabulated on [0, 1]. The ray is sampled at most `step` apart; each sign change is
    # refined by 4 regula-falsi steps. out = f + k mean_j exp(-alpha L_j).
    n_sub = coef.shape[0]
    c = np.empty(4)
    for r in range(p0.shape[0]):
        ax, ay, az = p0[r, 0], p0[r, 1], p0[r, 2]
        dx, dy, dz = p1[r, 0] - ax, p1[r, 1] - ay, p1[r, 2] - az
        seg = math.sqrt(dx * dx + dy * dy + dz * dz)
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        if seg <= 0.0:
            out[r, 0] = f[r, 0] + k[r, 0]
            out[r, 1] = f[r, 1] + k[r, 1]
            out[r, 2] = f[r, 2] + k[r, 2]
            continue
        n_steps = max(2, int(seg / step) + 1)
        for jj in range(n_sub):
            for i in range(4):
                c[i] = coef[jj, i] / radius
            total = 0.0
            g_prev = 0.0
            f_prev = 0.0
            for j in range(n_steps + 1):
                fr = j / n_steps
                g = _gap(ax + fr * dx, ay + fr * dy, az + fr * dz, c, table, radius, h0)
                if j > 0:
                    if g_prev <= 0.0 and g <= 0.0:
                        total += fr - f_prev
                    elif g_prev <= 0.0 or g <= 0.0:
                        # bracket [fa, fb] with ga <= 0 < gb or ga > 0 >= gb
                        fa, ga, fb, gb = f_prev, g_prev, fr, g
                        for _ in range(4):
                            fm = fa + (fb - fa) * ga / (ga - gb)
                            gm = _gap(
                                ax + fm * dx,
                                ay + fm * dy,
                                az + fm * dz,
                                c,
                                table,
                                radius,
                                h0,
                            )
                            if (gm <= 0.0) == (ga <= 0.0):
                                fa, ga = fm, gm
                            else:
                                fb, gb = fm, gm
                        fx = fa + (fb - fa) * ga / (ga - gb)
                        total += (fx - f_prev) if g_prev <= 0.0 else (fr - fx)
                g_prev = g
                f_prev = fr
            length = total * seg
            t0 += math.exp(-alpha[0] * length)
            t1 += math.exp(-alpha[1] * length)
            t2 += math.exp(-alpha[2] * length)
        out[r, 0] = f[r, 0] + k[r, 0] * t0 / n_sub
        out[r, 1] = f[r, 1] + k[r, 1] * t1 / n_sub
        out[r, 2] = f[r, 2] + k[r, 2] * t2 / n_sub


@njit(cache=True, fastmath=True)
def _expose(
    lin: NDArray[np.float32],
    vignette: NDArray[np.float32],
    gain: NDArray[np.float32],
    noise: NDArray[np.float32],
    read2: float,
    scale: float,
    lut: NDArray[np.uint8],
    out: NDArray[np.uint8],
) -> None:  # pragma: no cover - compiled
    # electrons e = lin * vignette * gain (gain = lamp colour x full well), plus shot and
    # read noise sqrt(e + read^2) * N(0, 1); then the sRGB lookup table on e * scale
    n_lut = lut.shape[0]
    for i in range(lin.shape[0]):
        for j in range(lin.shape[1]):
            v = vignette[i, j, 0]
            for ch in range(3):
                e = max(lin[i, j, ch] * v * gain[ch], 0.0)
                e += math.sqrt(e + read2) * noise[i, j, ch]
                q = min(max(e * scale, 0.0), n_lut - 1.0)
                out[i, j, ch] = lut[int(q)]


def _mode_table(n: int = 2048, *, planar: bool = False) -> NDArray[np.float64]:
    rho = np.linspace(0.0, 1.0, n + 1)
    if planar:
        return np.ones((2, n + 1))
    tab = np.empty((2, n + 1))
    for i, xi in enumerate((XI_11, XI_12)):
        with np.errstate(invalid="ignore", divide="ignore"):
            tab[i] = np.where(rho > 0, _j1(xi * rho) / np.maximum(rho, 1e-300), xi / 2)
        tab[i] /= _j1(np.array(xi))
    return tab


def _marker_texture(card: MarkerCard, cells: int = 12) -> NDArray[np.float64]:
    """Reflectance of the card face: marker plus a one-marker-cell white border."""
    cv2 = require("cv2", extra="vision", purpose="sloshlab.vision.synthetic2")
    dic = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, card.dictionary))
    bits = int(dic.markerSize) + 2
    img = cv2.aruco.generateImageMarker(dic, card.marker_id, bits * cells, borderBits=1)
    tex = np.pad(img, cells, constant_values=255).astype(np.float64) / 255.0
    return np.asarray(0.04 + 0.84 * tex)


@dataclass
class _View:
    """What one camera sees, precomputed (linear radiance at lamp gain 1, no vignette)."""

    static: NDArray[np.float32]  # (H, W, 3)
    vignette: NDArray[np.float32]  # (H, W, 1)
    pix: NDArray[np.int64]  # (m,) flat indices of dynamic pixels
    ss2: int
    p0: NDArray[np.float32]  # (m ss2, 3) band segment start, container frame
    p1: NDArray[np.float32]  # (m ss2, 3)
    k: NDArray[np.float32]  # (m ss2, 3) radiance reaching the band times transmissions
    f: NDArray[np.float32]  # (m ss2, 3) added reflection


def _scene_radiance(
    o: NDArray[np.float64],
    d: NDArray[np.float64],
    container: Container,
    card: MarkerCard,
    lighting: Lighting,
    dye: Dye,
    band: tuple[float, float],
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
]:
    """Per ray: static radiance, band segment ends, factor K, reflection F (world frame)."""
    n = d.shape[0]
    t_hit = np.full(n, np.inf)
    rad = np.full((n, 3), lighting.room)
    # soft-box: 3x3 points on a 0.25 m square at (0, -0.45, 0.40), facing the scene
    box_c = np.array([0.0, -0.45, 0.40])
    box_n = -box_c / np.linalg.norm(box_c)
    e1 = np.cross(box_n, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e1, box_n)
    box_pts = [
        box_c + 0.125 * (i * e1 + j * e2) for i in (-1, 0, 1) for j in (-1, 0, 1)
    ]

    def irradiance(p: NDArray[np.float64], nrm: NDArray[np.float64]) -> Any:
        e = np.zeros(p.shape[0])
        for q in box_pts:
            v = q - p
            dist2 = np.sum(v * v, axis=1)
            lv = v / np.sqrt(dist2)[:, None]
            cos_s = np.clip(lv @ nrm if nrm.ndim == 1 else np.sum(lv * nrm, 1), 0, None)
            cos_l = np.clip(-(lv @ box_n), 0, None)
            e += lighting.front / 9 * cos_s * cos_l / dist2
        return e

    # back panel y = 0.17 (emissive)
    y_p = 0.17
    with np.errstate(divide="ignore", invalid="ignore"):
        tp = (y_p - o[:, 1]) / d[:, 1]
    pp = o + np.nan_to_num(tp)[:, None] * d
    on = (tp > 0) & (np.abs(pp[:, 0]) < 5.0) & (pp[:, 2] > 0) & (pp[:, 2] < 1.0)
    rr2 = pp[on, 0] ** 2 + (pp[on, 2] - 0.11) ** 2
    fall = lighting.backlight_floor + (1 - lighting.backlight_floor) * np.exp(
        -rr2 / (2 * lighting.backlight_falloff**2)
    )
    rad[on] = (lighting.backlight * fall)[:, None]
    t_hit[on] = tp[on]
    # table z = 0 in front of the panel
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = -o[:, 2] / d[:, 2]
    pt = o + np.nan_to_num(tt)[:, None] * d
    on = (tt > 0) & (tt < t_hit) & (pt[:, 1] < y_p)
    alb = np.asarray(lighting.table_albedo, dtype=np.float64)
    rad[on] = (
        alb[None, :] * irradiance(pt[on], np.array([0.0, 0.0, 1.0]))[:, None] / np.pi
    )
    t_hit[on] = tt[on]
    # marker card
    m2w = card.marker2world()
    w2m = np.linalg.inv(m2w)
    om = o @ w2m[:3, :3].T + w2m[:3, 3]
    dm = d @ w2m[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        tm = -om[:, 2] / dm[:, 2]
    pm = om + np.nan_to_num(tm)[:, None] * dm
    tex = _marker_texture(card)
    cells = 12  # the quiet zone of _marker_texture, in texture pixels
    half = card.size / 2 * tex.shape[0] / (tex.shape[0] - 2 * cells)
    on = (tm > 0) & (tm < t_hit) & (np.abs(pm[:, 0]) < half) & (np.abs(pm[:, 1]) < half)
    ti = ((half - pm[on, 1]) / (2 * half) * tex.shape[0]).astype(int)
    tj = ((pm[on, 0] + half) / (2 * half) * tex.shape[1]).astype(int)
    refl = tex[ti.clip(0, tex.shape[0] - 1), tj.clip(0, tex.shape[1] - 1)]
    pw = o[on] + tm[on, None] * d[on]
    e_card = irradiance(pw, m2w[:3, 2])
    rad[on] = (refl * e_card / np.pi)[:, None] * np.ones(3)
    t_hit[on] = tm[on]
    # glass cylinder and the liquid
    R, wall = container.radius, container.wall
    t0o, t1o, side = _cylinder(o, d, R + wall, container.height)
    t0i, t1i, _ = _cylinder(o, d, R, container.height)
    hit = (t1o > t0o) & (t0o < t_hit)
    inner = hit & (t1i > t0i)
    glass = np.where(hit, (t1o - t0o) - np.where(inner, t1i - t0i, 0.0), 0.0)
    # Fresnel (Schlick, n = 1.5) at the outer surface, entry and exit
    pe = o + np.where(hit, t0o, 0.0)[:, None] * d
    nrm = np.zeros_like(pe)
    nrm[:, :2] = pe[:, :2] / np.maximum(np.hypot(pe[:, 0], pe[:, 1]), 1e-12)[:, None]
    cos_i = np.abs(np.sum(d * nrm, axis=1))
    r0 = 0.04
    fr = np.where(hit & side, r0 + (1 - r0) * (1 - cos_i) ** 5, 0.0)
    refl_d = d - 2 * np.sum(d * nrm, axis=1)[:, None] * nrm
    to_box = (box_c - pe) / np.linalg.norm(box_c - pe, axis=1)[:, None]
    ang = np.arccos(np.clip(np.sum(refl_d * to_box, axis=1), -1, 1))
    env = lighting.room + 0.9 * np.exp(-(ang**2) / (2 * 0.12**2))
    f_add = (fr * env)[:, None] * np.ones(3)
    alpha_glass = np.array([9.0, 5.0, 7.0])
    trans = ((1 - fr) ** 2)[:, None] * np.exp(-glass[:, None] * alpha_glass[None, :])
    trans = np.where(hit[:, None], trans, 1.0)
    # liquid chord: below the band always liquid, inside the band sampled per frame
    alpha = np.asarray(dye.absorption, dtype=np.float64)
    z_lo, z_hi = band
    # a horizontal ray is given a tiny upward slope (it stays at its height over 1 km)
    dz = np.where(np.abs(d[:, 2]) < 1e-12, 1e-12, d[:, 2])
    tz_lo = (z_lo - o[:, 2]) / dz
    tz_hi = (z_hi - o[:, 2]) / dz
    ta, tb = np.minimum(tz_lo, tz_hi), np.maximum(tz_lo, tz_hi)
    t0 = np.where(inner, t0i, 0.0)
    t1 = np.where(inner, t1i, 0.0)
    # the part of [t0, t1] with z < z_lo (d_z != 0) is full liquid
    up = dz > 0
    lo_a = np.where(up, t0, np.maximum(t0, tz_lo))
    lo_b = np.where(up, np.minimum(t1, tz_lo), t1)
    l_fix = np.where(inner, np.clip(lo_b - lo_a, 0.0, None), 0.0)
    ba = np.maximum(t0, ta)
    bb = np.minimum(t1, tb)
    in_band = inner & (bb > ba)
    ba = np.where(in_band, ba, 0.0)
    bb = np.where(in_band, bb, 0.0)
    k = rad * trans * np.exp(-l_fix[:, None] * alpha[None, :])
    # the static image takes a rest surface (z = h0) in the band
    h0 = container.fill_height
    th0 = (h0 - o[:, 2]) / dz
    lb = np.where(
        up,
        np.clip(np.minimum(bb, th0) - ba, 0, None),
        np.clip(bb - np.maximum(ba, th0), 0, None),
    )
    static = k * np.exp(-np.where(in_band, lb, 0.0)[:, None] * alpha[None, :]) + f_add
    p0 = o + ba[:, None] * d
    p1 = o + bb[:, None] * d
    return static, p0, p1, k, f_add


def _fine_pixels(
    lens: Lens,
    cam2world: NDArray[np.float64],
    container: Container,
    card: MarkerCard,
    margin: int = 3,
) -> NDArray[np.bool_]:
    """Pixels to supersample: the container's and the marker card's bounding boxes."""
    W, H = lens.width, lens.height
    R = container.radius + container.wall
    ang = np.linspace(0, 2 * np.pi, 49)
    pts = [
        [R * np.cos(a), R * np.sin(a), z]
        for z in np.linspace(0, container.height, 9)
        for a in ang
    ]
    m2w = card.marker2world()
    hc = card.size * 0.75
    pts += [
        list(m2w[:3, :3] @ [sx * hc, sy * hc, 0.0] + m2w[:3, 3])
        for sx in (-1, 1)
        for sy in (-1, 1)
    ]
    w2c = np.linalg.inv(cam2world)
    pc = np.asarray(pts) @ w2c[:3, :3].T + w2c[:3, 3]
    mask = np.zeros((H, W), dtype=bool)
    front = pc[:, 2] > 1e-3
    if not front.all():
        mask[:] = True
        return mask
    uv = lens.project(pc)
    for sel in (slice(0, len(pts) - 4), slice(len(pts) - 4, None)):
        u0, v0 = np.floor(uv[sel].min(axis=0)).astype(int) - margin
        u1, v1 = np.ceil(uv[sel].max(axis=0)).astype(int) + margin
        mask[max(v0, 0) : max(min(v1, H), 0), max(u0, 0) : max(min(u1, W), 0)] = True
    return mask


def _trace(
    lens: Lens,
    cam2world: NDArray[np.float64],
    su: NDArray[np.float64],
    sv: NDArray[np.float64],
    scene: tuple[Container, MarkerCard, Lighting, Dye, tuple[float, float]],
) -> tuple[NDArray[np.float64], ...]:
    """:func:`_scene_radiance` for the pixel positions ``(su, sv)``, in chunks."""
    outs: list[tuple[NDArray[np.float64], ...]] = []
    step = 300_000
    for i in range(0, su.size, step):
        d_cam = lens.rays(np.stack([su[i : i + step], sv[i : i + step]], axis=-1))
        d = d_cam @ cam2world[:3, :3].T
        o = np.broadcast_to(cam2world[:3, 3], d.shape)
        outs.append(_scene_radiance(o, d, *scene))
    return tuple(np.concatenate([o[j] for o in outs]) for j in range(5))


def _build_view(
    lens: Lens,
    cam2world: NDArray[np.float64],
    container: Container,
    card: MarkerCard,
    lighting: Lighting,
    dye: Dye,
    band: tuple[float, float],
    ss: int,
) -> _View:
    W, H = lens.width, lens.height
    scene = (container, card, lighting, dye, band)
    uu, vv = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    fine = _fine_pixels(lens, cam2world, container, card).ravel()
    coarse = np.flatnonzero(~fine)
    static = np.empty((H * W, 3), dtype=np.float32)
    if coarse.size:
        stat = _trace(lens, cam2world, uu.ravel()[coarse], vv.ravel()[coarse], scene)[0]
        static[coarse] = stat
    fine_pix = np.flatnonzero(fine)
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    ou, ov = np.meshgrid(offs, offs)
    ss2 = ss * ss
    su = (uu.ravel()[fine_pix, None] + ou.ravel()[None, :]).ravel()
    sv = (vv.ravel()[fine_pix, None] + ov.ravel()[None, :]).ravel()
    stat, p0, p1, k, f = _trace(lens, cam2world, su, sv, scene)
    static[fine_pix] = stat.reshape(-1, ss2, 3).mean(axis=1)
    seg = np.linalg.norm(p1 - p0, axis=1).reshape(-1, ss2)
    dyn = np.flatnonzero((seg > 0).any(axis=1))
    sel = (dyn[:, None] * ss2 + np.arange(ss2)[None, :]).ravel()
    # vignette: cos(angle to the optical axis)^k, from the undistorted rays
    d_c = lens.rays(np.stack([uu.ravel(), vv.ravel()], axis=-1))
    vig = (d_c[:, 2] ** lighting.vignette).reshape(H, W, 1).astype(np.float32)
    return _View(
        static.reshape(H, W, 3),
        vig,
        fine_pix[dyn],
        ss2,
        *(np.ascontiguousarray(a[sel], dtype=np.float32) for a in (p0, p1, k, f)),
    )


def _render_linear(
    view: _View,
    coef: NDArray[np.float64],
    container: Container,
    dye: Dye,
    table: NDArray[np.float64],
    step: float,
) -> NDArray[np.float32]:
    """Linear radiance (H, W, 3) averaged over the sub-frame coefficients (k, 4)."""
    img = view.static.copy()
    if view.pix.size == 0:
        return img
    rad = np.empty((view.p0.shape[0], 3), dtype=np.float32)
    _band_radiance(
        view.p0,
        view.p1,
        view.k,
        view.f,
        np.ascontiguousarray(coef, dtype=np.float64),
        np.asarray(dye.absorption, dtype=np.float64),
        table,
        container.radius,
        container.fill_height,
        step,
        rad,
    )
    img.reshape(-1, 3)[view.pix] = rad.reshape(-1, view.ss2, 3).mean(axis=1)
    return img


# ---------------------------------------------------------------------- writing


@dataclass(frozen=True)
class Experiment2:
    """What :func:`render_experiment` wrote, with the ground truth.

    Attributes
    ----------
    directory : Path
        The folder (``left.mp4``, ``right.mp4``, ``left.yaml``, ``right.yaml``,
        ``setup.yaml``, ``truth.csv``).
    container : Container
        The container.
    sloshing : BesselSloshing
        The surface motion.
    t_left : ndarray, shape (n,)
        Left frame times = master time [s].
    offset : float
        ``t_left - t_right`` [s] (the right camera starts later).
    cam2world : dict of str to ndarray
        Camera poses (4, 4).
    marker2world : ndarray, shape (4, 4)
        Marker pose.
    lens : Lens
        The lens of both cameras.
    render_seconds : float
        Wall time of rendering and encoding [s].
    """

    directory: Path
    container: Container
    sloshing: BesselSloshing
    t_left: NDArray[np.float64]
    offset: float
    cam2world: dict[str, NDArray[np.float64]]
    marker2world: NDArray[np.float64]
    lens: Lens
    render_seconds: float = field(default=0.0)

    def eta(self, t_master: npt.ArrayLike) -> NDArray[np.float64]:
        """Return the true peak of the contact line above rest [m] at master times (n,) [s]."""
        return self.sloshing.wall_eta(t_master, self.container)


def _encoder(av: Any, path: Path, lens: Lens, fps: Fraction, bitrate: float) -> Any:
    out = av.open(str(path), "w")
    st = out.add_stream("libx264", rate=fps)
    st.width, st.height, st.pix_fmt = lens.width, lens.height, "yuv420p"
    st.bit_rate = int(bitrate)
    st.options = {
        "preset": "veryfast",
        "profile": "high",
        "g": "60",
        "bf": "2",
        "maxrate": str(int(1.25 * bitrate)),
        "bufsize": str(int(bitrate)),
    }
    st.codec_context.time_base = 1 / fps
    return out, st


def render_experiment(
    directory: str | Path,
    *,
    resolution: tuple[int, int] = (640, 360),
    duration: float = 2.0,
    fps: Fraction = Fraction(60000, 1001),
    left: CameraPlacement | None = None,
    right: CameraPlacement | None = None,
    yaw: float = math.radians(70.0),
    camera_height: float | None = None,
    lens: Lens | None = None,
    container: Container | None = None,
    sloshing: BesselSloshing | None = None,
    dye: Dye | None = None,
    lighting: Lighting | None = None,
    sensor: Sensor | None = None,
    marker: MarkerCard | None = None,
    offset: float = 0.1517,
    bitrate: float | None = None,
    supersampling: int | None = None,
    surface_step: float = 0.008,
    seed: int = 0,
) -> Experiment2:
    """Render a two-camera experiment folder that ``sloshlab measure`` reads.

    Parameters
    ----------
    directory : str or Path
        Output folder (created).
    resolution : tuple of int
        ``(width, height)`` [px]; the lens is scaled from 1920x1080.
    duration : float
        Length of each take [s].
    fps : Fraction
        Frame rate [Hz].
    left, right : CameraPlacement, optional
        Camera placements; by default the same height and distance at azimuths
        ``-yaw/2`` and ``+yaw/2``. A placement given without an azimuth keeps 0.
    yaw : float
        Angle between the default cameras [rad].
    camera_height : float, optional
        Height of the default cameras above the table [m] (default 0.115).
    lens : Lens, optional
        The 1920x1080 lens of both cameras.
    container, sloshing, dye, lighting, sensor, marker : optional
        Scene parameters (defaults: the dataclasses' defaults).
    offset : float
        Start delay of the right camera, ``t_left - t_right`` [s].
    bitrate : float, optional
        H.264 bitrate [bit/s]; default 50 Mbit/s at 1080p scaled by the pixel count.
    supersampling : int, optional
        Rays per pixel side over the container and the marker (default 2 up to
        1280 px wide, 1 above).
    surface_step : float
        Largest distance between the samples of a ray against the surface [m]; each
        crossing is then refined by regula falsi.
    seed : int
        Noise seed.

    Returns
    -------
    Experiment2

    Raises
    ------
    ConfigError
        A parameter out of range (resolution, duration, supersampling, shutter, the
        surface reaching the container rim, a camera inside the container).
    """
    import time

    t_wall = time.perf_counter()
    av = require("av", extra="vision", purpose="sloshlab.vision.synthetic2")
    yaml = require("yaml", extra="vision", purpose="sloshlab.vision.synthetic2")
    from sloshlab.vision.cameras import CameraIntrinsics, write_intrinsics

    W, H = (int(v) for v in resolution)
    if W < 64 or H < 36:
        msg = f"resolution must be at least 64x36 px, got {W}x{H}"
        raise ConfigError(msg)
    if supersampling is None:
        supersampling = 2 if W <= 1280 else 1
    if not (duration > 0 and supersampling >= 1 and 0 < surface_step <= 0.02):
        msg = (
            f"duration must be > 0, supersampling >= 1 and surface_step in (0, 0.02] m, "
            f"got {duration}, {supersampling}, {surface_step}"
        )
        raise ConfigError(msg)
    lens = (lens or Lens()).scaled(W, H)
    container = container or Container()
    sloshing = sloshing or BesselSloshing()
    dye = dye or Dye()
    lighting = lighting or Lighting()
    sensor = sensor or Sensor()
    card = marker or MarkerCard()
    if not (0 < sensor.shutter <= 1 and sensor.blur_samples >= 1):
        msg = f"sensor.shutter must be in (0, 1] and blur_samples >= 1, got {sensor}"
        raise ConfigError(msg)
    amax = sloshing.max_height()
    if (
        container.fill_height + amax >= container.height
        or amax >= container.fill_height
    ):
        msg = (
            f"the surface can reach {amax * 1e3:.1f} mm from rest: it would leave the "
            f"container (fill {container.fill_height * 1e3:.1f} mm, wall "
            f"{container.height * 1e3:.1f} mm)"
        )
        raise ConfigError(msg)
    height = CameraPlacement.height if camera_height is None else camera_height
    left = left or CameraPlacement(height=height, azimuth=-yaw / 2)
    right = right or CameraPlacement(
        height=left.height, distance=left.distance, azimuth=yaw / 2
    )
    for nm, pl in (("left", left), ("right", right)):
        if pl.distance <= container.radius + container.wall + 0.01:
            msg = f"camera {nm}: distance {pl.distance} m is inside the container"
            raise ConfigError(msg)
    bitrate = float(bitrate or 50e6 * W * H / (1920 * 1080))
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    band = (
        container.fill_height - amax - 1e-3,
        container.fill_height + amax + 1e-3,
    )
    table = _mode_table(planar=sloshing.planar)
    n = int(math.floor(duration * fps))
    period = 1.0 / float(fps)
    t_left = np.arange(n, dtype=np.float64) * period
    exposure = sensor.shutter * period
    sub = (np.arange(sensor.blur_samples) + 0.5) / sensor.blur_samples - 0.5
    noise_pool = [rng.standard_normal((H, W, 3)).astype(np.float32) for _ in range(6)]
    lut_n = 4096
    lut = np.round(255 * srgb_encode(np.linspace(0, 1, lut_n))).astype(np.uint8)
    rgb = np.empty((H, W, 3), dtype=np.uint8)
    m2w = card.marker2world()
    poses: dict[str, NDArray[np.float64]] = {}
    for name, pl, shift in (("left", left, 0.0), ("right", right, offset)):
        c2w = pl.cam2world(container)
        poses[name] = c2w
        view = _build_view(
            lens, c2w, container, card, lighting, dye, band, supersampling
        )
        fout, st = _encoder(av, out / f"{name}.mp4", lens, fps, bitrate)
        try:
            for k in range(n):
                tm = t_left[k] + shift
                coef = sloshing.coefficients(tm + exposure * sub, container)
                lin = _render_linear(view, coef, container, dye, table, surface_step)
                r = min(max(tm / duration, 0.0), 1.0)
                gain = 1.0 + r * (lighting.ramp_gain - 1.0)
                temp = lighting.temperature + r * (
                    (lighting.ramp_temperature or lighting.temperature)
                    - lighting.temperature
                )
                col = (gain * _planck_rgb(temp)).astype(np.float32)
                _expose(
                    lin,
                    view.vignette,
                    (col * sensor.full_well).astype(np.float32),
                    noise_pool[int(rng.integers(len(noise_pool)))],
                    float(sensor.read_noise**2),
                    (lut_n - 1) / sensor.full_well,
                    lut,
                    rgb,
                )
                frame = av.VideoFrame.from_ndarray(
                    np.ascontiguousarray(rgb), format="rgb24"
                )
                frame.pts = k
                frame.time_base = 1 / fps
                for pkt in st.encode(frame):
                    fout.mux(pkt)
            for pkt in st.encode(None):
                fout.mux(pkt)
        finally:
            fout.close()
        intr = CameraIntrinsics(
            lens.camera_matrix(), np.asarray(lens.dist), lens.width, lens.height
        )
        write_intrinsics(out / f"{name}.yaml", intr)
    w2m = np.linalg.inv(m2w)
    setup = {
        "marker": {
            "dictionary": card.dictionary,
            "id": card.marker_id,
            "size_m": card.size,
        },
        "container": {
            "radius_m": container.radius,
            "fill_height_m": container.fill_height,
            "bottom_center_in_marker_m": [float(v) for v in w2m[:3, 3]],
            "axis_in_marker": [float(v) for v in w2m[:3, 2]],
        },
        "cameras": {
            "left": {"video": "left.mp4", "intrinsics": "left.yaml"},
            "right": {"video": "right.mp4", "intrinsics": "right.yaml"},
        },
        "sync": {"offset_s": float(offset)},
    }
    (out / "setup.yaml").write_text(yaml.safe_dump(setup, sort_keys=False))
    coef = sloshing.coefficients(t_left, container)
    eta = sloshing.wall_eta(t_left, container)
    with (out / "truth.csv").open("w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["t", "eta", "mode1_c", "mode1_s", "mode2_c", "mode2_s"])
        for i in range(n):
            wr.writerow(
                [f"{t_left[i]:.9f}", f"{eta[i]:.9e}"] + [f"{v:.9e}" for v in coef[i]]
            )
    return Experiment2(
        out,
        container,
        sloshing,
        t_left,
        offset,
        poses,
        m2w,
        lens,
        time.perf_counter() - t_wall,
    )
