"""Measure the sloshing height from an experiment folder with two videos.

The folder holds the two videos, their intrinsics (OpenCV FileStorage YAML) and a
``setup.yaml``::

    marker: {dictionary: DICT_6X6_250, id: 0, size_m: 0.039}
    container:
      radius_m: 0.049
      fill_height_m: 0.078
      bottom_center_in_marker_m: [x, y, z]
      axis_in_marker: [0, 1, 0]          # the lab's marker frame has Y up
    cameras:
      left:  {video: left.mp4,  intrinsics: left.yaml}
      right: {video: right.mp4, intrinsics: right.yaml}

Optional keys: ``cameras.<name>.extrinsics`` (a pose file from ``sloshlab calibrate
extrinsics``; otherwise the marker is found in the first frames), ``cameras.<name>.crop``
(``[x0, y0, x1, y1]`` px, a manual override of the automatic crop),
``rest_frames`` (default 20: the first frames of both videos, and of their overlap, show
the liquid at rest), ``sync: {offset_s: ..., min_zscore: 10, max_offset_s: ...}``.

Pipeline: audio sync -> marker pose of each camera (median corners over the rest frames,
IPPE_SQUARE) -> crop from the container geometry projected into each camera ->
HSV thresholds calibrated on the rest frames -> one streaming pass per video (upper edge
per column of the liquid connected to the always-wet bottom of the crop; the thesis
method uses the largest blob and its highest pixel) -> the right camera's edges interpolated to the left frame
times (sub-frame alignment) -> plane fit (default) or thesis triangulation -> eta relative
to the median of the rest frames.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import CalibrationError, ConfigError, DataFileError
from sloshlab.vision._camera_pass import _camera_pass, _CameraTrack
from sloshlab.vision.experiment import (
    CameraSetup,
    ContainerSpec,
    ExperimentSetup,
    container_frame,
    read_setup,
)
from sloshlab.vision.measurement import Measurement

__all__ = [
    "CameraSetup",
    "ContainerSpec",
    "ExperimentSetup",
    "Measurement",
    "container_frame",
    "measure_experiment",
    "read_setup",
]

Method = Literal["model", "plane", "thesis"]


def _gaps(t: NDArray[np.float64], fps: float) -> NDArray[np.bool_]:
    """Return True for frames that follow a dropped frame (time step > 1.5 periods)."""
    dt = np.diff(t)
    nominal = 1.0 / fps if fps > 0 else float(np.median(dt))
    gap = np.zeros(t.size, bool)
    gap[1:] = dt > 1.5 * nominal
    return gap


def measure_experiment(
    directory: str | Path,
    *,
    method: Method = "plane",
    thresholds: Literal["calibrated", "thesis"] = "calibrated",
    setup_name: str = "setup.yaml",
    progress: bool = False,
    on_stage: Callable[[str], None] | None = None,
    max_amplitude: float | None = None,
    edge_depth: float | None = None,
    shape: Literal["plane", "bessel", "bessel2"] = "bessel2",
    transfer: Literal["srgb", "linear"] = "srgb",
    level: Literal["rest", "fit"] = "rest",
    edge_rule: Literal["point", "ray_mean"] = "point",
) -> Measurement:
    """Measure the sloshing height eta(t) from an experiment folder.

    Parameters
    ----------
    directory : str or Path
        Folder holding ``setup.yaml``, the videos and the intrinsics.
    method : {"plane", "model", "thesis"}
        ``"plane"`` (default): back-project the upper edge (the 30 % saturation
        crossing) onto the wall and fit the surface plane; ``"model"``: the forward edge
        model (:mod:`sloshlab.vision.edge_model`): the sub-pixel edge from the colour
        profile in linear light, and the surface fitted so that each edge ray's path in
        the liquid is the edge depth; ``"thesis"``: triangulate the highest pixels.
    thresholds : {"calibrated", "thesis"}
        ``"calibrated"`` (default): lighting-normalised HSV thresholds calibrated on the
        rest frames; ``"thesis"``: the lab's fixed thresholds, for comparison.
    setup_name : str
        Name of the setup file in the folder.
    progress : bool
        Show a progress bar (needs tqdm).
    on_stage : callable, optional
        Called with a short description at each stage (for logging).
    max_amplitude : float, optional
        Largest sloshing height the liquid can reach [m], for the test against the
        neighbouring frames (:mod:`sloshlab.vision.quality`); default 1.25 times the
        series' 99th percentile of |eta|, at least 2 mm.
    edge_depth : float, optional
        ``method="model"``: the edge ray's path in the liquid [m]; default: calibrated
        on the video (:func:`~sloshlab.vision.edge_model.calibrate_depth`).
    shape : {"bessel2", "bessel", "plane"}
        ``method="model"``: surface shape between the wall points (see
        :func:`~sloshlab.vision.surface.fit_planes`). ``"bessel2"`` (default): the
        first antisymmetric mode, and the second in the frames whose edge the first
        does not explain (the surface inside the wall rising above the contact line),
        with the ``ray_mean`` rule; its edge depth is calibrated with the first mode
        and the ``point`` rule.
    transfer : {"srgb", "linear"}
        ``method="model"``: how the videos encode light (see
        :class:`~sloshlab.vision.segment.HsvThresholds`).
    edge_rule : {"point", "ray_mean"}
        ``method="model"``, ``shape="bessel"``: the point at the edge depth along each
        edge ray, or the mean along its path from its silhouette (see
        :func:`~sloshlab.vision.surface.fit_planes`); ``shape="bessel2"`` always uses
        ``ray_mean`` in its fit.
    level : {"rest", "fit"}
        ``method="plane"`` or ``"model"``: the surface's level on the axis. ``"rest"``
        (default): the rest plane's, as volume conservation requires of a plane or an
        m = 1 mode, so ``eta = R |g - g0|`` from the fitted slope ``g`` alone, and each
        camera's points get their own level in the fit (a nuisance parameter: the edge
        sits a tilt-dependent distance below the contact line, nearly the same along
        the wall one camera sees; :func:`~sloshlab.vision.surface.fit_planes`
        ``levels="camera"``). ``"fit"``: one shared fitted level and
        ``eta = (c - c0) + R |g - g0|``, which takes in every level error of the edge
        (the behaviour before issue 15's session 3; for comparison). The rest-frame
        check (still liquid) always uses the fitted level.

    Returns
    -------
    Measurement

    Raises
    ------
    DataFileError
        Missing or inconsistent files (no audio, resolution mismatch, ...).
    CalibrationError
        Marker not found, container not found, audio correlation too weak.
    """
    from sloshlab.vision.quality import plane_eta_uncertainty
    from sloshlab.vision.surface import (
        fit_planes,
        peak_from_planes,
        triangulate_midpoints,
    )
    from sloshlab.vision.sync import sync_videos
    from sloshlab.vision.video import probe_video

    if shape not in ("bessel2", "bessel", "plane") or transfer not in (
        "srgb",
        "linear",
    ):
        msg = (
            f"shape must be 'bessel2', 'bessel' or 'plane' and transfer 'srgb' or "
            f"'linear', got {shape!r}, {transfer!r}"
        )
        raise ConfigError(msg)
    if edge_rule not in ("point", "ray_mean"):
        msg = f"edge_rule must be 'point' or 'ray_mean', got {edge_rule!r}"
        raise ConfigError(msg)
    if edge_depth is not None and not (0.0 <= edge_depth < 0.05):
        msg = f"edge_depth must be in [0, 0.05) m, got {edge_depth!r}"
        raise ConfigError(msg)
    if level not in ("rest", "fit"):
        msg = f"level must be 'rest' or 'fit', got {level!r}"
        raise ConfigError(msg)
    if method not in ("model", "plane", "thesis"):
        msg = f"method must be 'model', 'plane' or 'thesis', got {method!r}"
        raise ConfigError(msg)
    if thresholds not in ("calibrated", "thesis"):
        msg = f"thresholds must be 'calibrated' or 'thesis', got {thresholds!r}"
        raise ConfigError(msg)
    stage = on_stage or (lambda s: None)
    setup = read_setup(Path(directory) / setup_name)
    li, ri = probe_video(setup.left.video), probe_video(setup.right.video)
    if (li.width, li.height) != (ri.width, ri.height):
        msg = (
            f"the videos have different resolutions: {setup.left.video} is "
            f"{li.width}x{li.height}, {setup.right.video} is {ri.width}x{ri.height}"
        )
        raise DataFileError(msg)
    if setup.sync_offset is not None:
        offset, zscore = setup.sync_offset, float("nan")
    else:
        stage("audio sync")
        s = sync_videos(
            setup.left.video,
            setup.right.video,
            min_zscore=setup.min_zscore,
            max_offset=setup.max_offset,
        )
        offset, zscore = s.offset, s.zscore
    stage("left camera")
    blob = method == "thesis"
    edge = (
        "profile" if method == "model" and thresholds == "calibrated" else "threshold"
    )
    L = _camera_pass(setup.left, setup, thresholds, progress, blob, edge, transfer, li)
    stage("right camera")
    Rt = _camera_pass(
        setup.right, setup, thresholds, progress, blob, edge, transfer, ri
    )
    # right frames on the left clock; keep left frames inside the right's span
    tr = Rt.t + offset
    inside = (L.t >= tr[0]) & (L.t <= tr[-1])
    if inside.sum() < setup.rest_frames + 2:
        msg = (
            f"the videos overlap for only {int(inside.sum())} frames after synchronisation "
            f"(offset {offset:+.4f} s)"
        )
        raise DataFileError(msg)
    idx = np.flatnonzero(inside)
    tl = L.t[idx]
    j = np.clip(np.searchsorted(tr, tl, side="right") - 1, 0, tr.size - 2)
    w = ((tl - tr[j]) / (tr[j + 1] - tr[j]))[:, None]
    r_edges = (1 - w) * Rt.edges[j] + w * Rt.edges[j + 1]
    r_tops = (1 - w) * Rt.tops[j] + w * Rt.tops[j + 1]
    gap_l = _gaps(L.t, L.fps)[idx]
    gap_r_all = _gaps(Rt.t, Rt.fps)
    gap_r = gap_r_all[j + 1]
    # a right-camera gap: do not interpolate across it, use the left camera alone
    r_edges[gap_r] = np.nan
    n = idx.size
    flags: list[list[str]] = [[] for _ in range(n)]
    for k in np.flatnonzero(gap_l).tolist():
        flags[k].append("left_gap")
    for k in np.flatnonzero(gap_r).tolist():
        flags[k].append("right_gap")
    spec = setup.container
    n_rest = setup.rest_frames
    info: dict[str, Any] = {
        "crop": {"left": L.roi, "right": Rt.roi},
        "thresholds": {"left": L.thresholds, "right": Rt.thresholds},
        "dropped_frames": {
            "left": int(_gaps(L.t, L.fps).sum()),
            "right": int(gap_r_all.sum()),
        },
        "fps": {"left": L.fps, "right": Rt.fps},
    }
    # what --debug needs to draw each frame (no pixels: the videos are decoded again)
    info["tracks"] = {
        "left": {
            "video": setup.left.video,
            "intrinsics": L.intr,
            "cam2container": L.cam2container,
            "roi": L.roi,
            "u_cols": L.u_cols,
            "frame_index": idx,
            "edges": L.edges[idx],
            "top": L.tops[idx],
        },
        "right": {
            "video": setup.right.video,
            "intrinsics": Rt.intr,
            "cam2container": Rt.cam2container,
            "roi": Rt.roi,
            "u_cols": Rt.u_cols,
            "frame_index": j + (w[:, 0] >= 0.5),
            "edges": r_edges,
            "top": r_tops,
        },
    }
    info["radius"] = spec.radius
    stage("height")
    if method in ("model", "plane"):
        cams = []
        for trk, e in ((L, L.edges[idx]), (Rt, r_edges)):
            u = np.broadcast_to(trk.u_cols, e.shape)
            pix = np.stack([u, e.astype(np.float64)], axis=-1)
            d = np.full((*e.shape, 3), np.nan)
            ok = np.isfinite(e)
            d[ok] = trk.rays(pix[ok])
            cams.append((trk.center, d))
        depth = None
        if method == "model" and edge_depth is not None:
            depth = [float(edge_depth) for _ in cams]
        elif method == "model":
            depth = _edge_depths(cams, spec, n_rest, info, shape, edge_rule)
        # the plane method's wall points are on the wall, where every shape is the plane
        if method == "plane":
            shape = "plane"
        fit = fit_planes(
            cams,
            spec.radius,
            init=(spec.fill_height, 0.0, 0.0),
            depth=depth,
            shape=shape,
            levels="camera" if level == "rest" else "shared",
            edge_rule=edge_rule,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN: raised below
            rest = np.nanmedian(fit.coef[:n_rest], axis=0)
        if not np.all(np.isfinite(rest)):
            msg = "no liquid surface found in the rest frames"
            raise CalibrationError(msg)
        eta, peak = peak_from_planes(fit.coef, rest, spec.radius, level=level)
        # each camera alone, started from the joint fit: their disagreement is a
        # measure of the error and a per-frame consistency test (with the fitted level:
        # one camera's slope alone is poorly conditioned along its line of sight, and
        # its level and slope errors cancel at the wall it sees)
        init_c = np.where(np.isfinite(fit.coef), fit.coef, [spec.fill_height, 0.0, 0.0])
        eta_cam = []
        for k, c in enumerate(cams):
            # bessel2: one camera alone keeps the joint fit's second mode
            f1 = fit_planes(
                [c],
                spec.radius,
                init=init_c,
                n_iter=3,
                depth=None if depth is None else [depth[k]],
                shape=shape,
                edge_rule=edge_rule,
                mode2=None if fit.mode2 is None else np.nan_to_num(fit.mode2),
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN: a NaN camera
                r1 = np.nanmedian(f1.coef[:n_rest], axis=0)
            eta_cam.append(
                peak_from_planes(f1.coef, r1, spec.radius, level="fit")[0]
                if np.all(np.isfinite(r1))
                else np.full(n, np.nan)
            )
        cam_diff = eta_cam[0] - eta_cam[1]
        assert fit.cov is not None
        u_fit = plane_eta_uncertainty(fit.coef, fit.cov, rest, spec.radius, level=level)
        # the rest check sees the level too: a still surface keeps it, a moving one not
        c_rest = fit.coef[:n_rest]
        _check_rest_is_still(
            peak_from_planes(c_rest, rest, spec.radius, level="fit")[0],
            plane_eta_uncertainty(
                c_rest, fit.cov[:n_rest], rest, spec.radius, level="fit"
            ),
            tl[:n_rest] - L.t[0],
        )
        n_ok_rest = float(np.median(fit.n_points[:n_rest]))
        cover = np.clip(fit.n_points / max(n_ok_rest, 1.0), 0, 1)
        rms = np.nan_to_num(fit.rms, nan=np.inf)
        conf = cover * fit.inlier_fraction * np.exp(-0.5 * (rms / 1e-3) ** 2)
        rest_level = float(rest[0])
        one_cam = [np.isfinite(c[1][..., 0]).sum(axis=1) == 0 for c in cams]
        for i in range(n):
            if one_cam[0][i] != one_cam[1][i]:
                flags[i].append("one_camera")
            if not np.isfinite(eta[i]):
                flags[i].append("no_liquid" if fit.n_points[i] == 0 else "few_points")
        info["plane"] = fit
        info["eta_camera"] = {"left": eta_cam[0], "right": eta_cam[1]}
    else:
        pl = L.tops[idx]
        pr = r_tops
        dl = np.full((n, 3), np.nan)
        dr = np.full((n, 3), np.nan)
        okl, okr = np.isfinite(pl).all(1), np.isfinite(pr).all(1) & ~gap_r
        dl[okl] = L.rays(pl[okl])
        dr[okr] = Rt.rays(pr[okr])
        pts, gap = triangulate_midpoints(L.center, dl, Rt.center, dr)
        if not np.isfinite(pts[:n_rest, 2]).any():
            msg = "no liquid surface found in the rest frames"
            raise CalibrationError(msg)
        z0 = float(np.nanmedian(pts[:n_rest, 2]))
        eta = pts[:, 2] - z0
        peak = pts
        rest_level = z0
        conf = np.where(
            np.isfinite(eta), np.exp(-0.5 * (np.nan_to_num(gap) / 3e-3) ** 2), 0.0
        )
        for i in range(n):
            if not np.isfinite(eta[i]):
                flags[i].append("no_liquid")
        info["ray_gap"] = gap
        cam_diff = np.full(n, np.nan)
        u_fit = 0.5 * gap  # the midpoint is half the ray gap from either ray
        _check_rest_is_still(eta[:n_rest], u_fit[:n_rest], tl[:n_rest] - L.t[0])
    conf = np.where(np.isfinite(eta), conf, 0.0)
    for k in np.flatnonzero(gap_r | gap_l).tolist():
        conf[k] *= 0.5
    t_out = tl - L.t[0]
    eta_u, quality = _quality(
        t_out, eta, cam_diff, u_fit, (L, Rt), spec, n_rest, max_amplitude
    )
    for k in np.flatnonzero(quality["spike"]).tolist():
        flags[k].append("spike")
    for k in np.flatnonzero(quality["cameras_disagree"]).tolist():
        flags[k].append("cameras_disagree")
    outlier = quality["spike"] | quality["cameras_disagree"]
    eta = np.where(outlier, np.nan, eta)
    eta_u = np.where(outlier, np.nan, eta_u)
    peak = np.where(outlier[:, None], np.nan, peak)
    conf = np.where(outlier, 0.0, conf)
    info["quality"] = quality
    return Measurement(
        t_out,
        eta,
        peak,
        conf,
        ["|".join(f) for f in flags],
        method,
        float(offset),
        float(zscore),
        rest_level,
        {"left": L.pose, "right": Rt.pose},
        info,
        eta_u,
    )


def _edge_depths(
    cams: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    spec: ContainerSpec,
    n_rest: int,
    info: dict[str, Any],
    shape: Literal["plane", "bessel", "bessel2"],
    edge_rule: Literal["point", "ray_mean"] = "point",
) -> list[float]:
    """Return each camera's edge depth ``tau`` [m] (see :mod:`.edge_model`).

    ``shape="bessel2"`` calibrates with the first mode and the ``point`` rule: the
    camera-agreement depth of that model is the one that reads both generators best
    (issue 15, Session 6); the two-mode fit's single cameras share its second mode.
    """
    from sloshlab.vision.edge_model import calibrate_depth

    cal = calibrate_depth(
        cams,
        spec.radius,
        (spec.fill_height, 0.0, 0.0),
        n_rest,
        shape="bessel" if shape == "bessel2" else shape,
        edge_rule="point" if shape == "bessel2" else edge_rule,
    )
    info["edge_model"] = cal
    return [cal.depth for _ in cams]


#: The rest frames' surface may leave their median plane by this much at the wall [m]
#: (or by ``_REST_SIGMAS`` of the fit's own standard uncertainty there, if larger)
#: before the rest is refused. A still take on the project's renderer reads 0.04 mm RMS,
#: the lab's takes 0.1-0.3 mm; the moving "rest" of issue 15's cause 1 read 1-4 mm.
_REST_MOTION_BOUND = 1e-3
_REST_SIGMAS = 4.0


def _check_rest_is_still(
    eta: NDArray[np.float64], u: NDArray[np.float64], t: NDArray[np.float64]
) -> None:
    """Refuse a rest reference whose surface moves.

    ``eta`` is measured relative to the median of these same frames, so a still rest reads
    only the fit's noise, and a moving one reads its motion at the wall. A frame moves when
    ``|eta| > max(_REST_MOTION_BOUND, _REST_SIGMAS u)``; the rest is refused when more than
    half of the rest frames with a surface move.

    Parameters
    ----------
    eta : ndarray, shape (n_rest,)
        Height of the rest frames' surface above their median plane at the wall [m].
    u : ndarray, shape (n_rest,)
        Its standard uncertainty from the fit [m].
    t : ndarray, shape (n_rest,)
        Their times on the output clock [s].

    Raises
    ------
    CalibrationError
        If most rest frames move, naming them, the motion seen and what to do.
    """
    ok = np.isfinite(eta)
    if not ok.any():
        return
    bound = np.maximum(_REST_MOTION_BOUND, _REST_SIGMAS * np.nan_to_num(u, nan=0.0))
    moving = ok & (np.abs(np.nan_to_num(eta)) > bound)
    if 2 * int(moving.sum()) <= int(ok.sum()):
        return
    e = eta[ok]
    frames = np.flatnonzero(moving)
    msg = (
        f"the rest frames 0-{eta.size - 1} (t = {t[0]:.3f}-{t[-1]:.3f} s) are not "
        f"still: {frames.size} of {int(ok.sum())} leave their median surface by more "
        f"than max({_REST_MOTION_BOUND * 1e3:.1f} mm, {_REST_SIGMAS:g} sigma of the "
        f"fit) at the wall (up to {np.max(np.abs(e)) * 1e3:.2f} mm; frames "
        f"{frames[:8].tolist()}{' ...' if frames.size > 8 else ''}; first to last "
        f"{(e[-1] - e[0]) * 1e3:+.2f} mm). The height is measured from that rest, so "
        f"it would be wrong: film the liquid still before the motion, or set "
        f"rest_frames in setup.yaml to frames that are still"
    )
    raise CalibrationError(msg)


def _robust_std(x: NDArray[np.float64]) -> float:
    x = x[np.isfinite(x)]
    if x.size < 3:
        return float("nan")
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def _quality(
    t: NDArray[np.float64],
    eta: NDArray[np.float64],
    cam_diff: NDArray[np.float64],
    u_fit: NDArray[np.float64],
    tracks: tuple[_CameraTrack, _CameraTrack],
    spec: ContainerSpec,
    n_rest: int,
    max_amplitude: float | None,
) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Per-sample standard uncertainty [m] and the outlier tests (see ``quality``)."""
    from sloshlab.vision.quality import find_spikes, spike_bound

    # calibration: the marker reprojection error as a length at the container
    u_cal_cam = []
    for trk in tracks:
        dist = float(np.linalg.norm(trk.center - [0.0, 0.0, spec.fill_height]))
        u_cal_cam.append(
            trk.pose.reprojection_error * dist / trk.intr.camera_matrix[0, 0]
        )
    u_cal = float(np.hypot(*u_cal_cam) / 2.0)
    # the two cameras: the mean of two estimates d apart has a standard error |d| / 2
    both = np.isfinite(cam_diff)
    typical = float(np.median(np.abs(cam_diff[both]))) if both.any() else 0.0
    u_cam = np.where(both, 0.5 * np.abs(np.nan_to_num(cam_diff)), typical)
    eta_u = np.sqrt(np.nan_to_num(u_fit, nan=0.0) ** 2 + u_cam**2 + u_cal**2)
    eta_u = np.where(np.isfinite(eta), eta_u, np.nan)
    # outliers against the neighbouring frames
    noise = _robust_std(eta[:n_rest])
    noise = max(noise if np.isfinite(noise) else 0.0, 5e-5)
    fin = np.abs(eta[np.isfinite(eta)])
    if max_amplitude is None:
        amp = max(1.25 * float(np.quantile(fin, 0.99)) if fin.size else 0.0, 2e-3)
    else:
        amp = float(max_amplitude)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0 / 60.0
    sb = spike_bound(spec.radius, spec.fill_height, dt, amp, noise)
    spike = find_spikes(eta, sb.bound)
    # outliers against the other camera: each single-camera fit sees only part of the
    # wall, so in motion the two disagree systematically and smoothly (on the project's
    # renderer up to 3 mm with the cameras 45 mm above the surface, 8 mm at 0.2 m high,
    # on frames whose joint fit is within 1.4 mm). A frame is an outlier when its
    # disagreement leaves the running median of its 11 neighbours by more than
    # max(3 mm, 5 sigma of the rest scatter, 5 sigma of that residual over the series):
    # one camera misread in that frame.
    from scipy import ndimage

    sd = _robust_std(cam_diff[:n_rest])
    sd = max(sd if np.isfinite(sd) else 0.0, 5e-5)
    cam_bound = max(3e-3, 5.0 * sd)
    disagree = np.zeros(cam_diff.size, bool)
    if both.sum() >= 3:
        k_all = np.arange(cam_diff.size)
        filled = np.interp(k_all, k_all[both], cam_diff[both])
        trend = ndimage.median_filter(filled, size=11, mode="nearest")
        resid = filled - trend
        # and beyond 5 robust sigmas of the series' own frame-to-frame scatter of it
        spread = _robust_std(resid[both])
        cam_bound = max(cam_bound, 5.0 * spread if np.isfinite(spread) else 0.0)
        disagree = both & (np.abs(resid) > cam_bound)
    quality: dict[str, Any] = {
        "spike": spike,
        "cameras_disagree": disagree,
        "spike_bound": sb,
        "camera_bound": cam_bound,
        "u_calibration": u_cal,
        "camera_difference": cam_diff,
    }
    return eta_u, quality
