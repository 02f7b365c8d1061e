"""The second, independent generator (:mod:`sloshlab.vision.synthetic2`) and today's
measurement on it.

The generator's physics is checked against independent computations: the Bessel
function from its power series (not scipy), Beer-Lambert through a chord of known
length, ray/surface lengths by brute-force sampling with scipy's J1, the lens against
OpenCV's ``projectPoints``, the marker pose against OpenCV's detector, and the linear
dispersion relation against the lab's free-decay frequency. The end-to-end test asserts
the issue-15 targets (eta RMS <= 0.3 mm, |peak bias| <= 2 %) where today's pipeline
meets them and is a strict xfail where it does not.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("cv2")
pytest.importorskip("av")

from sloshlab.errors import ConfigError  # noqa: E402
from sloshlab.vision import synthetic2 as s2  # noqa: E402


def _j1_series(x: float) -> float:
    """J1 from its power series, sum (-1)^m (x/2)^(2m+1) / (m! (m+1)!)."""
    return math.fsum(
        (-1) ** m * (x / 2) ** (2 * m + 1) / (math.factorial(m) * math.factorial(m + 1))
        for m in range(40)
    )


def test_xi_are_the_zeros_of_j1_derivative() -> None:
    # J1'(x) = (J1(x + h) - J1(x - h)) / 2h from the series
    h = 1e-6
    for xi in (s2.XI_11, s2.XI_12):
        d = (_j1_series(xi + h) - _j1_series(xi - h)) / (2 * h)
        assert abs(d) < 1e-8


def test_bessel_surface_matches_the_analytic_j1_shape() -> None:
    c = s2.Container()
    sl = s2.BesselSloshing(amplitude1=0.02, amplitude2=0.004, rotation=0.3)
    t = 1.3
    C1, S1, C2, S2 = sl.coefficients([t], c)[0]
    R = c.radius
    for rho in (0.0, 0.3, 0.7, 1.0):
        for th in np.linspace(0, 2 * np.pi, 7):
            x, y = rho * R * np.cos(th), rho * R * np.sin(th)
            want = 0.0
            for (cc, ss), xi in (((C1, S1), s2.XI_11), ((C2, S2), s2.XI_12)):
                amp, th0 = math.hypot(cc, ss), math.atan2(ss, cc)
                want += amp * _j1_series(xi * rho) / _j1_series(xi) * math.cos(th - th0)
            got = float(sl.height(np.array(x), np.array(y), t, c))
            assert got == pytest.approx(want, abs=1e-12)
    # eta is the highest point of the contact line over the wall (rest = 0)
    th = np.linspace(0, 2 * np.pi, 20001)
    wall = sl.height(R * np.cos(th), R * np.sin(th), t, c)
    assert float(sl.wall_eta([t], c)[0]) == pytest.approx(float(wall.max()), abs=1e-9)


def test_bessel_modes_keep_the_volume() -> None:
    c = s2.Container()
    sl = s2.BesselSloshing()
    r = np.linspace(0, c.radius, 801)
    th = np.linspace(0, 2 * np.pi, 721)[:-1]
    rr, tt = np.meshgrid(r, th)
    h = sl.height(rr * np.cos(tt), rr * np.sin(tt), 1.1, c)
    vol = np.trapezoid(h.mean(axis=0) * 2 * np.pi * r, r)
    assert abs(vol) < 1e-9 * c.radius**2


def test_first_mode_frequency_is_the_lab_free_decay() -> None:
    # the lab's container (R = 49 mm, h = 78 mm) decays freely at 3.03 Hz (issue-15 notes)
    f11, f12 = s2.Container(radius=0.049, fill_height=0.078).frequencies()
    assert f11 == pytest.approx(3.03, abs=0.05)
    assert f12 > 1.5 * f11


def _ray_through(o: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = target - o
    return o[None, :], (d / np.linalg.norm(d))[None, :]


def test_beer_lambert_through_a_diameter() -> None:
    # a horizontal ray below the surface through the axis crosses 2R of liquid
    c = s2.Container()
    dye = s2.Dye((120.0, 35.0, 9.0))
    o, d = _ray_through(np.array([0.0, -0.3, 0.03]), np.array([0.0, 0.0, 0.03]))
    band = (c.fill_height - 0.02, c.fill_height + 0.02)
    args = (c, s2.MarkerCard(center=(0.0, -0.5, -1.0)), s2.Lighting())
    wet, _, _, _, refl = s2._scene_radiance(o, d, *args, dye, band)
    dry = s2._scene_radiance(o, d, *args, s2.Dye((0.0, 0.0, 0.0)), band)[0]
    # the wall's reflection is added in front of the liquid; the rest is transmitted
    assert 0.0 < refl[0, 0] < 0.05 * dry[0, 0]
    want = np.exp(-np.array(dye.absorption) * 2 * c.radius)
    np.testing.assert_allclose((wet - refl)[0] / (dry - refl)[0], want, rtol=1e-9)


def _brute_length(
    p0: np.ndarray, p1: np.ndarray, sl: s2.BesselSloshing, t: float, c: s2.Container
) -> float:
    f = np.linspace(0, 1, 200001)
    p = p0[None, :] + f[:, None] * (p1 - p0)[None, :]
    h = c.fill_height + sl.height(p[:, 0], p[:, 1], t, c)
    below = (p[:, 2] <= h).astype(float)
    return float(np.trapezoid(below, f) * np.linalg.norm(p1 - p0))


@settings(max_examples=25, deadline=None)
@given(
    st.floats(0.0, 1.0),
    st.floats(0.0, 2 * np.pi),
    st.floats(0.0, 1.0),
    st.floats(0.0, 2 * np.pi),
    st.floats(0.55, 3.0),
)
def test_path_below_the_surface_matches_brute_force(
    r0: float, th0: float, r1: float, th1: float, t: float
) -> None:
    # segments inside the container (the surface is defined for r <= R only)
    c = s2.Container()
    sl = s2.BesselSloshing()
    R, h0, a = c.radius, c.fill_height, sl.max_height() + 1e-3
    q0, q1 = 0.995 * R * math.sqrt(r0), 0.995 * R * math.sqrt(r1)
    p0 = np.array([q0 * math.cos(th0), q0 * math.sin(th0), h0 - a], dtype=np.float32)
    p1 = np.array([q1 * math.cos(th1), q1 * math.sin(th1), h0 + a], dtype=np.float32)
    alpha = np.array([100.0, 0.0, 0.0])
    out = np.empty((1, 3), dtype=np.float32)
    one = np.ones((1, 3), dtype=np.float32)
    s2._band_radiance(
        p0[None],
        p1[None],
        one,
        np.zeros((1, 3), dtype=np.float32),
        sl.coefficients([t], c),
        alpha,
        s2._mode_table(),
        R,
        h0,
        0.008,
        out,
    )
    got = -math.log(float(out[0, 0])) / alpha[0]
    want = _brute_length(p0.astype(float), p1.astype(float), sl, t, c)
    assert got == pytest.approx(want, abs=2e-5)


def test_liquid_path_of_camera_rays_matches_brute_force() -> None:
    # rays from a camera 0.20 m high into the container: the liquid path the renderer
    # uses (fixed part below the band + the sampled band) against brute-force sampling
    # of the whole inner chord, found here by its own ray/cylinder quadratic
    c = s2.Container()
    sl = s2.BesselSloshing()
    t = 0.95
    cam = s2.CameraPlacement(height=0.20, azimuth=-0.6).cam2world(c)
    rng = np.random.default_rng(1)
    a = sl.max_height() + 1e-3
    r = 0.97 * c.radius * np.sqrt(rng.uniform(0, 1, 40))
    th = rng.uniform(0, 2 * np.pi, 40)
    targets = np.column_stack(
        [
            r * np.cos(th),
            r * np.sin(th),
            rng.uniform(c.fill_height - 2 * a, c.fill_height + a, 40),
        ]
    )
    o = np.broadcast_to(cam[:3, 3], targets.shape).copy()
    d = targets - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    band = (c.fill_height - a, c.fill_height + a)
    card = s2.MarkerCard(center=(0.0, -0.5, -1.0))
    alpha = np.array([100.0, 0.0, 0.0])
    _, p0, p1, k, f = s2._scene_radiance(
        o, d, c, card, s2.Lighting(), s2.Dye(tuple(alpha)), band
    )
    k_dry = s2._scene_radiance(o, d, c, card, s2.Lighting(), s2.Dye((0, 0, 0)), band)[3]
    out = np.empty((len(d), 3), dtype=np.float32)
    s2._band_radiance(
        p0.astype(np.float32),
        p1.astype(np.float32),
        k.astype(np.float32),
        f.astype(np.float32),
        sl.coefficients([t], c),
        alpha,
        s2._mode_table(),
        c.radius,
        c.fill_height,
        0.008,
        out,
    )
    got = -np.log((out[:, 0] - f[:, 0]) / k_dry[:, 0]) / alpha[0]
    for i in range(len(d)):
        # inner chord: |o_xy + s d_xy| = R, clipped to 0 <= z <= height
        A = d[i, 0] ** 2 + d[i, 1] ** 2
        B = o[i, 0] * d[i, 0] + o[i, 1] * d[i, 1]
        C = o[i, 0] ** 2 + o[i, 1] ** 2 - c.radius**2
        s0, s1 = (
            (-B - math.sqrt(B * B - A * C)) / A,
            (-B + math.sqrt(B * B - A * C)) / A,
        )
        zs = sorted([(0.0 - o[i, 2]) / d[i, 2], (c.height - o[i, 2]) / d[i, 2]])
        s0, s1 = max(s0, zs[0]), min(s1, zs[1])
        want = _brute_length(o[i] + s0 * d[i], o[i] + s1 * d[i], sl, t, c)
        assert got[i] == pytest.approx(want, abs=5e-5), i


def test_lens_projection_matches_opencv() -> None:
    cv2 = pytest.importorskip("cv2")
    lens = s2.Lens().scaled(640, 360)
    pts = np.array([[0.05, -0.03, 0.3], [-0.12, 0.07, 0.25], [0.0, 0.0, 1.0]])
    uv_cv, _ = cv2.projectPoints(
        pts.reshape(-1, 1, 3),
        np.zeros(3),
        np.zeros(3),
        lens.camera_matrix(),
        np.array(lens.dist),
    )
    np.testing.assert_allclose(lens.project(pts), uv_cv.reshape(-1, 2), atol=1e-9)
    # rays invert the projection
    uv = np.array([[3.0, 5.0], [320.0, 180.0], [630.0, 350.0]])
    np.testing.assert_allclose(lens.project(lens.rays(uv)), uv, atol=1e-8)
    # the principal point is the optical axis
    np.testing.assert_allclose(
        lens.rays([[lens.cx, lens.cy]])[0], [0.0, 0.0, 1.0], atol=1e-12
    )


def test_srgb_and_lamp_colour() -> None:
    # IEC 61966-2-1 reference points
    np.testing.assert_allclose(
        s2.srgb_encode([0.0, 0.0031308, 0.18, 0.5, 1.0]),
        [0.0, 0.04045, 0.46135, 0.73536, 1.0],
        atol=2e-5,
    )
    np.testing.assert_allclose(s2._planck_rgb(5600.0), 1.0, atol=1e-12)
    warm = s2._planck_rgb(3500.0)
    assert warm[0] > 1.0 > warm[2]  # a warmer lamp is redder than the white balance


def test_bad_parameters_raise() -> None:
    with pytest.raises(ConfigError, match="resolution"):
        s2.render_experiment("/nonexistent", resolution=(10, 10))
    with pytest.raises(ConfigError, match="leave the container"):
        s2.render_experiment(
            "/nonexistent", sloshing=s2.BesselSloshing(amplitude1=0.09)
        )
    with pytest.raises(ConfigError, match="inside the container"):
        s2.render_experiment("/nonexistent", left=s2.CameraPlacement(distance=0.03))


# ----------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def nominal(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, Any]:
    """The nominal 640x360 take (cameras 43 mm above rest, 70 deg apart), measured."""
    from sloshlab.vision.measure import measure_experiment

    exp = s2.render_experiment(
        tmp_path_factory.mktemp("gen2") / "nominal", duration=2.0, seed=3
    )
    return exp, measure_experiment(exp.directory)


def test_files_are_what_measure_reads(nominal: tuple[Any, Any]) -> None:
    from sloshlab.vision.cameras import estimate_marker_pose, read_intrinsics
    from sloshlab.vision.measure import read_setup
    from sloshlab.vision.video import frame_gray, iter_frames, probe_video

    exp, _ = nominal
    d = Path(exp.directory)
    setup = read_setup(d / "setup.yaml")
    info = probe_video(d / "left.mp4")
    assert (info.width, info.height) == (640, 360)
    assert abs(info.fps - 60000 / 1001) < 1e-6
    truth = np.loadtxt(d / "truth.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(truth[:, 1], exp.eta(truth[:, 0]), atol=1e-12)
    # the marker found by OpenCV is where the generator put it
    frames = iter_frames(d / "left.mp4")
    try:
        grays = [frame_gray(fr) for _, fr in (next(frames) for _ in range(5))]
    finally:
        frames.close()
    pose = estimate_marker_pose(
        grays,
        read_intrinsics(d / "left.yaml"),
        dictionary=setup.dictionary,
        marker_id=setup.marker_id,
        size=setup.marker_size,
    )
    # (OpenCV's corners of a 40 px marker sit up to 0.5 px inside the true ones, so the
    # pose is about 1 % too far and up to 1 deg off; measured 0.9 deg with a 32 mm marker)
    want = np.linalg.inv(exp.cam2world["left"]) @ exp.marker2world
    dist = np.linalg.norm(want[:3, 3])
    assert np.linalg.norm(pose.marker2cam[:3, 3] - want[:3, 3]) < 0.015 * dist
    cosang = (np.trace(pose.marker2cam[:3, :3].T @ want[:3, :3]) - 1) / 2
    assert math.degrees(math.acos(min(1.0, cosang))) < 1.5
    # the container axis in the marker frame is the world z axis
    np.testing.assert_allclose(
        np.linalg.inv(exp.marker2world)[:3, 2], setup.container.axis, atol=1e-9
    )


def _errors(nominal: tuple[Any, Any]) -> tuple[np.ndarray, float, float]:
    exp, m = nominal
    truth = exp.eta(m.t)
    ok = np.isfinite(m.eta)
    return m.eta[ok] - truth[ok], m.peak_eta(), float(truth.max())


def test_rest_frames_read_zero(nominal: tuple[Any, Any]) -> None:
    exp, m = nominal
    rest = (m.t < exp.sloshing.t_start) & np.isfinite(m.eta)
    assert np.sqrt(np.mean(m.eta[rest] ** 2)) < 0.3e-3


@pytest.mark.xfail(
    strict=True,
    reason="the fixed-threshold edge (default plane method, rest level, a level per "
    "camera) gives eta RMS 0.90 mm (p90 1.60 mm, max 2.11 mm) on this 640x360 take "
    "(0.96 mm with the fitted level); --method model: 0.25 mm",
)
def test_eta_rms_meets_the_target(nominal: tuple[Any, Any]) -> None:
    err, _, _ = _errors(nominal)
    assert np.sqrt(np.mean(err**2)) <= 0.3e-3


@pytest.mark.xfail(
    strict=True,
    reason="the fixed-threshold edge reads this take's peak +6.4 % high with the rest "
    "level. It read +1.8 % with the fitted level, where a level error of the edge "
    "cancelled a slope error (-8.9 % on a planar surface); --method model: -0.8 %",
)
def test_peak_bias_meets_the_target(nominal: tuple[Any, Any]) -> None:
    _, peak, peak_true = _errors(nominal)
    assert abs(peak - peak_true) / peak_true <= 0.02
