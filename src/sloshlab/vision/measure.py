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

import csv
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._figures import new_figure, save_figure
from sloshlab._optional import require
from sloshlab._progress import progress_bar
from sloshlab.errors import CalibrationError, ConfigError, DataFileError
from sloshlab.vision.cameras import CameraIntrinsics, MarkerPose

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


@dataclass(frozen=True)
class CameraSetup:
    """One camera of an experiment (paths resolved against the folder)."""

    name: str
    video: Path
    intrinsics: Path
    extrinsics: Path | None = None
    crop: tuple[int, int, int, int] | None = None


@dataclass(frozen=True)
class ContainerSpec:
    """The cylindrical container in the marker frame (SI units)."""

    radius: float
    fill_height: float
    bottom_center: NDArray[np.float64]
    axis: NDArray[np.float64]


@dataclass(frozen=True)
class ExperimentSetup:
    """Contents of ``setup.yaml``."""

    path: Path
    dictionary: str
    marker_id: int
    marker_size: float
    container: ContainerSpec
    left: CameraSetup
    right: CameraSetup
    rest_frames: int = 20
    sync_offset: float | None = None
    min_zscore: float = 10.0
    max_offset: float | None = None


def _get(d: Any, key: str, path: Path, where: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        msg = f"{path}: missing key {where}{key}"
        raise DataFileError(msg)
    return d[key]


def _num(v: Any, path: Path, where: str, *, positive: bool = False) -> float:
    if isinstance(v, bool):  # YAML yes/no/true: float(True) would be 1.0
        msg = f"{path}: {where} must be a number, got {v!r}"
        raise DataFileError(msg)
    try:
        x = float(v)
    except (TypeError, ValueError) as err:
        msg = f"{path}: {where} must be a number, got {v!r}"
        raise DataFileError(msg) from err
    if not np.isfinite(x) or (positive and x <= 0):
        msg = f"{path}: {where} must be a {'positive ' if positive else ''}finite number, got {v!r}"
        raise DataFileError(msg)
    return x


def _int(v: Any, path: Path, where: str, *, minimum: int) -> int:
    """Return an integer >= ``minimum`` (1.7 is refused, not truncated to 1)."""
    x = _num(v, path, where)
    if x != round(x) or x < minimum or abs(x) > 2**31:
        msg = f"{path}: {where} must be an integer >= {minimum}, got {v!r}"
        raise DataFileError(msg)
    return int(x)


def _vec3(v: Any, path: Path, where: str) -> NDArray[np.float64]:
    if not isinstance(v, list | tuple) or len(v) != 3:
        msg = f"{path}: {where} must be a list of 3 numbers, got {v!r}"
        raise DataFileError(msg)
    return np.array([_num(x, path, where) for x in v])


_KNOWN_KEYS: dict[str, tuple[str, ...]] = {
    "": ("marker", "container", "cameras", "rest_frames", "sync"),
    "marker.": ("dictionary", "id", "size_m"),
    "container.": (
        "radius_m",
        "fill_height_m",
        "bottom_center_in_marker_m",
        "axis_in_marker",
    ),
    "cameras.": ("left", "right"),
    "cameras.left.": ("video", "intrinsics", "extrinsics", "crop"),
    "cameras.right.": ("video", "intrinsics", "extrinsics", "crop"),
    "sync.": ("offset_s", "min_zscore", "max_offset_s"),
}


def _check_keys(d: Any, where: str, path: Path) -> None:
    """Refuse unknown keys (a typo in an optional key would otherwise be ignored)."""
    import difflib

    if not isinstance(d, dict):
        if where:
            msg = f"{path}: {where.rstrip('.')} must be a mapping, got {d!r}"
            raise DataFileError(msg)
        return
    known = _KNOWN_KEYS[where]
    for key in d:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
            hint = f"; did you mean {where}{close[0]}?" if close else ""
            msg = (
                f"{path}: unknown key {where}{key}{hint} (known keys: "
                f"{', '.join(known)})"
            )
            raise DataFileError(msg)
        sub = f"{where}{key}."
        if sub in _KNOWN_KEYS and d[key] is not None:
            _check_keys(d[key], sub, path)


def _same_file(a: Path, b: Path) -> bool:
    """Return True if two paths are the same file or have identical contents."""
    import hashlib

    if a.samefile(b):
        return True
    if a.stat().st_size != b.stat().st_size:
        return False
    with a.open("rb") as fa, b.open("rb") as fb:
        return (
            hashlib.sha256(fa.read(1 << 20)).digest()
            == hashlib.sha256(fb.read(1 << 20)).digest()
        )


def read_setup(path: str | Path) -> ExperimentSetup:
    """Read and validate ``setup.yaml`` (see the module docstring).

    Raises
    ------
    DataFileError
        Missing file or key, wrong type, a referenced file that does not exist; the
        message names the file and the key.
    """
    yaml = require("yaml", extra="vision", purpose="sloshlab.vision.measure")
    p = Path(path)
    if not p.is_file():
        msg = f"setup file {p} does not exist"
        raise DataFileError(msg)
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as err:
        msg = f"{p} is not valid YAML: {err}"
        raise DataFileError(msg) from err
    if not isinstance(data, dict):
        msg = f"{p}: expected a mapping with keys marker, container, cameras"
        raise DataFileError(msg)
    _check_keys(data, "", p)
    mk = _get(data, "marker", p, "")
    ct = _get(data, "container", p, "")
    cams = _get(data, "cameras", p, "")
    axis = _vec3(
        _get(ct, "axis_in_marker", p, "container."), p, "container.axis_in_marker"
    )
    if np.linalg.norm(axis) < 1e-9:
        msg = f"{p}: container.axis_in_marker must not be zero"
        raise DataFileError(msg)
    from sloshlab._plausible import container_problem

    radius = _num(
        _get(ct, "radius_m", p, "container."), p, "container.radius_m", positive=True
    )
    fill = _num(
        _get(ct, "fill_height_m", p, "container."),
        p,
        "container.fill_height_m",
        positive=True,
    )
    bad = container_problem(radius, fill)
    if bad is not None:
        key = "container.radius_m" if bad[0] == "radius" else "container.fill_height_m"
        msg = f"{p}: {key} = {bad[1]!r}: {bad[2]}"
        raise DataFileError(msg)
    container = ContainerSpec(
        radius,
        fill,
        _vec3(
            _get(ct, "bottom_center_in_marker_m", p, "container."),
            p,
            "container.bottom_center_in_marker_m",
        ),
        axis / np.linalg.norm(axis),
    )
    cam_setups = {}
    for name in ("left", "right"):
        c = _get(cams, name, p, "cameras.")
        video = p.parent / str(_get(c, "video", p, f"cameras.{name}."))
        intr = p.parent / str(_get(c, "intrinsics", p, f"cameras.{name}."))
        for f, key in ((video, "video"), (intr, "intrinsics")):
            if not f.is_file():
                msg = f"{p}: cameras.{name}.{key} file {f} does not exist"
                raise DataFileError(msg)
        ext = c.get("extrinsics")
        ext_p = None if ext is None else p.parent / str(ext)
        if ext_p is not None and not ext_p.is_file():
            msg = f"{p}: cameras.{name}.extrinsics file {ext_p} does not exist"
            raise DataFileError(msg)
        crop = c.get("crop")
        if crop is not None:
            if not isinstance(crop, list) or len(crop) != 4:
                msg = f"{p}: cameras.{name}.crop must be [x0, y0, x1, y1] in pixels"
                raise DataFileError(msg)
            crop = tuple(_int(v, p, f"cameras.{name}.crop", minimum=0) for v in crop)
            if not (crop[0] < crop[2] and crop[1] < crop[3]):
                msg = f"{p}: cameras.{name}.crop needs x0 < x1 and y0 < y1, got {crop}"
                raise DataFileError(msg)
        cam_setups[name] = CameraSetup(name, video, intr, ext_p, crop)
    if _same_file(cam_setups["left"].video, cam_setups["right"].video):
        msg = (
            f"{p}: cameras.left.video and cameras.right.video are the same video "
            f"({cam_setups['left'].video}); the two cameras need their own recordings"
        )
        raise DataFileError(msg)
    sync = data.get("sync") or {}
    rest = _int(data.get("rest_frames", 20), p, "rest_frames", minimum=1)
    return ExperimentSetup(
        p,
        str(_get(mk, "dictionary", p, "marker.")),
        _int(_get(mk, "id", p, "marker."), p, "marker.id", minimum=0),
        _num(_get(mk, "size_m", p, "marker."), p, "marker.size_m", positive=True),
        container,
        cam_setups["left"],
        cam_setups["right"],
        rest_frames=max(3, rest),
        sync_offset=None
        if sync.get("offset_s") is None
        else _num(sync["offset_s"], p, "sync.offset_s"),
        min_zscore=_num(sync.get("min_zscore", 10.0), p, "sync.min_zscore"),
        max_offset=None
        if sync.get("max_offset_s") is None
        else _num(sync["max_offset_s"], p, "sync.max_offset_s", positive=True),
    )


def container_frame(
    bottom_center: npt.ArrayLike, axis: npt.ArrayLike
) -> NDArray[np.float64]:
    """``container2marker`` transform: z = axis, x = marker x made orthogonal, y = z × x."""
    z = np.asarray(axis, dtype=np.float64)
    z = z / np.linalg.norm(z)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = ref - (ref @ z) * z
    x /= np.linalg.norm(x)
    from sloshlab.frames import transform_from

    return transform_from(np.stack([x, np.cross(z, x), z], axis=1), bottom_center)


# ----------------------------------------------------------------- camera pass


@dataclass
class _CameraTrack:
    name: str
    intr: CameraIntrinsics
    pose: MarkerPose
    cam2container: NDArray[np.float64]
    roi: tuple[int, int, int, int]
    t: NDArray[np.float64]
    edges: NDArray[np.float32]  # (n, n_cols) full-frame rows
    tops: NDArray[np.float64]  # (n, 2)
    area: NDArray[np.int64]
    thresholds: Any
    fps: float
    u_cols: NDArray[np.float64]  # full-frame u of each crop column
    step: int = 1

    @property
    def center(self) -> NDArray[np.float64]:
        return self.cam2container[:3, 3]

    def rays(self, pixels: NDArray[np.float64]) -> NDArray[np.float64]:
        """Container-frame ray directions for full-frame pixels (..., 2)."""
        return self.intr.rays(pixels) @ self.cam2container[:3, :3].T


def _grid(
    roi: tuple[int, int, int, int], step: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Full-frame coordinates of the crop pixel centres (columns, rows)."""
    x0, y0, x1, y1 = roi
    c0 = 0.5 * (step - 1)
    return (
        x0 + c0 + step * np.arange((x1 - x0) // step, dtype=float),
        y0 + c0 + step * np.arange((y1 - y0) // step, dtype=float),
    )


def _pixel_rays_container(
    intr: CameraIntrinsics,
    cam2container: NDArray[np.float64],
    roi: tuple[int, int, int, int],
    step: int,
) -> NDArray[np.float64]:
    uu, vv = np.meshgrid(*_grid(roi, step))
    return intr.rays(np.stack([uu, vv], axis=-1)) @ cam2container[:3, :3].T


def _segment_z_length(
    near: NDArray[np.float64], far: NDArray[np.float64], z_lo: float, z_hi: float
) -> NDArray[np.float64]:
    """Length of the chord near->far with z in [z_lo, z_hi]; 0 where NaN."""
    zn, zf = near[..., 2], far[..., 2]
    seg = np.linalg.norm(far - near, axis=-1)
    dz = zf - zn
    with np.errstate(invalid="ignore", divide="ignore"):
        ta = np.where(
            np.abs(dz) > 1e-12, (z_lo - zn) / dz, np.where(zn >= z_lo, -np.inf, np.inf)
        )
        tb = np.where(
            np.abs(dz) > 1e-12, (z_hi - zn) / dz, np.where(zn <= z_hi, np.inf, -np.inf)
        )
        lo = np.clip(np.minimum(ta, tb), 0.0, 1.0)
        hi = np.clip(np.maximum(ta, tb), 0.0, 1.0)
    out = seg * np.maximum(hi - lo, 0.0)
    return np.asarray(np.nan_to_num(out), dtype=np.float64)


def _auto_crop(
    intr: CameraIntrinsics,
    cam2container: NDArray[np.float64],
    spec: ContainerSpec,
    name: str,
) -> tuple[int, int, int, int]:
    R = spec.radius
    ang = np.linspace(0, 2 * np.pi, 73)
    zs = np.linspace(spec.fill_height - 0.5 * R, spec.fill_height + 0.75 * R, 6)
    pts = np.array(
        [[1.04 * R * np.cos(a), 1.04 * R * np.sin(a), z] for z in zs for a in ang]
    )
    container2cam = np.linalg.inv(cam2container)
    pc = pts @ container2cam[:3, :3].T + container2cam[:3, 3]
    if (pc[:, 2] <= 0.01).any():
        msg = (
            f"camera {name}: the container given in setup.yaml is (partly) behind the "
            "camera; check container.bottom_center_in_marker_m and the marker pose"
        )
        raise CalibrationError(msg)
    uv = intr.project(pc)
    u0, v0 = uv.min(axis=0)
    u1, v1 = uv.max(axis=0)
    wpx = u1 - u0
    u0, u1 = u0 - 0.15 * wpx, u1 + 0.15 * wpx
    box = np.array([np.floor(u0), np.floor(v0) - 2, np.ceil(u1) + 1, np.ceil(v1) + 3])
    clipped = np.clip(box, 0, [intr.width, intr.height, intr.width, intr.height])
    area = (box[2] - box[0]) * (box[3] - box[1])
    carea = max(clipped[2] - clipped[0], 0) * max(clipped[3] - clipped[1], 0)
    if wpx < 8 or carea < 0.6 * area:
        msg = (
            f"camera {name}: the container given in setup.yaml projects to "
            f"u in [{u0:.0f}, {u1:.0f}], v in [{v0:.0f}, {v1:.0f}] px, not inside the "
            f"{intr.width}x{intr.height} image; container not found"
        )
        raise CalibrationError(msg)
    return tuple(int(v) for v in clipped)  # type: ignore[return-value]


def _masks(
    intr: CameraIntrinsics,
    cam2container: NDArray[np.float64],
    roi: tuple[int, int, int, int],
    spec: ContainerSpec,
    step: int,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
    """Return expected liquid, background, lighting-reference masks (crop coords) and seed columns.

    Seed columns: those whose bottom crop row is deep in the liquid at rest.
    """
    from scipy import ndimage

    from sloshlab.vision.surface import wall_intersections

    R, h = spec.radius, spec.fill_height
    d = _pixel_rays_container(intr, cam2container, roi, step)
    o = cam2container[:3, 3]
    near, far, off = wall_intersections(o, d, R)
    L_rest = _segment_z_length(near, far, 0.0, h)
    L_high = _segment_z_length(near, far, 0.0, h + 0.15 * R)
    liquid = ndimage.binary_erosion(L_rest > 0.25 * R, iterations=2)
    background = (L_high == 0) & ~((off > 0.85) & (off < 1.25))
    # reference: backdrop beside the container, at heights just above the rest surface
    with np.errstate(invalid="ignore", divide="ignore"):
        dxy = d[..., :2]
        t_c = -(o[0] * dxy[..., 0] + o[1] * dxy[..., 1]) / np.sum(dxy * dxy, axis=-1)
    z_c = o[2] + t_c * d[..., 2]
    reference = (off > 1.3) & (z_c > h + 0.1 * R) & (z_c < h + 0.75 * R)
    if reference.sum() < 30:
        reference = np.zeros_like(reference)
        reference[:4] = True
    seeds = (L_rest[-1] > 0.25 * R) & (off[-1] < 0.9)
    return liquid, background, reference, seeds


def _camera_pass(
    cam: CameraSetup,
    setup: ExperimentSetup,
    thresholds_mode: str,
    progress: bool,
    largest_blob: bool,
    edge: str = "threshold",
    transfer: Literal["srgb", "linear"] = "srgb",
) -> _CameraTrack:
    from sloshlab.vision.cameras import read_intrinsics
    from sloshlab.vision.video import iter_frames, probe_video

    intr = read_intrinsics(cam.intrinsics)
    info = probe_video(cam.video)
    if (info.width, info.height) != intr.size:
        msg = (
            f"{cam.video} is {info.width}x{info.height} but its intrinsics {cam.intrinsics} "
            f"are for {intr.width}x{intr.height}"
        )
        raise DataFileError(msg)
    frames = iter_frames(cam.video)
    try:
        return _camera_pass_impl(
            cam,
            setup,
            thresholds_mode,
            progress,
            largest_blob,
            intr,
            info,
            frames,
            edge,
            transfer,
        )
    finally:
        frames.close()  # closes the file, also when calibration fails


def _camera_pass_impl(
    cam: CameraSetup,
    setup: ExperimentSetup,
    thresholds_mode: str,
    progress: bool,
    largest_blob: bool,
    intr: CameraIntrinsics,
    info: Any,
    frames: Any,
    edge: str = "threshold",
    transfer: Literal["srgb", "linear"] = "srgb",
) -> _CameraTrack:
    from sloshlab.frames import invert_transforms
    from sloshlab.vision.cameras import estimate_marker_pose, read_marker_pose
    from sloshlab.vision.segment import (
        THESIS_THRESHOLDS,
        LiquidSegmenter,
        calibrate_thresholds,
    )
    from sloshlab.vision.video import RoiConverter, frame_gray

    n_rest = setup.rest_frames
    head: list[tuple[float, Any]] = []
    for item in frames:
        head.append(item)
        if len(head) >= n_rest:
            break
    if len(head) < n_rest:
        msg = f"{cam.video} has only {len(head)} frames; need more than {n_rest}"
        raise DataFileError(msg)
    if cam.extrinsics is not None:
        pose = read_marker_pose(cam.extrinsics)
    else:
        pose = estimate_marker_pose(
            (frame_gray(fr) for _, fr in head),
            intr,
            dictionary=setup.dictionary,
            marker_id=setup.marker_id,
            size=setup.marker_size,
            source=f"{cam.video} (camera {cam.name})",
        )
    if pose.reprojection_error > 3.0:
        msg = (
            f"camera {cam.name}: marker reprojection error {pose.reprojection_error:.2f} px "
            "> 3 px; wrong intrinsics or marker size?"
        )
        raise CalibrationError(msg)
    spec = setup.container
    c2m = container_frame(spec.bottom_center, spec.axis)
    cam2container = invert_transforms(c2m) @ invert_transforms(pose.marker2cam)
    roi = (
        cam.crop
        if cam.crop is not None
        else _auto_crop(intr, cam2container, spec, cam.name)
    )
    x0, y0, x1, y1 = roi
    x0, y0, x1, y1 = x0 - x0 % 2, y0 - y0 % 2, x1 + x1 % 2, y1 + y1 % 2
    roi = (max(x0, 0), max(y0, 0), min(x1, intr.width), min(y1, intr.height))
    # crops wider than 400 px (1080p) are processed on the chroma grid (half resolution)
    step = 2 if roi[2] - roi[0] >= 400 else 1
    conv = RoiConverter(roi, half=step == 2)
    liquid, background, reference, seed_cols = _masks(
        intr, cam2container, roi, spec, step
    )
    rest_rois = [(t, conv(fr)) for t, fr in head]
    head.clear()
    if thresholds_mode == "thesis":
        thr = THESIS_THRESHOLDS
    else:
        thr = calibrate_thresholds(
            [b for _, b in rest_rois],
            liquid,
            background,
            reference,
            source=f"{cam.video} (camera {cam.name})",
            edge="profile" if edge == "profile" else "threshold",
            transfer=transfer,
        )
    seeds = None if largest_blob else seed_cols
    seg = LiquidSegmenter(thr, (roi[0], roi[1]), reference, seeds, step=step)
    if thresholds_mode != "thesis":
        _check_container(seg, rest_rois[0][1], liquid, background, cam.name)
    n_est = info.n_frames or int(info.duration * info.fps) or 0
    bar = progress_bar(n_est, f"camera {cam.name}", unit="frame", enabled=progress)
    ts: list[float] = []
    edges: list[NDArray[np.float32]] = []
    tops: list[tuple[float, float]] = []
    areas: list[int] = []

    def consume(t: float, roi_img: NDArray[np.uint8]) -> None:
        fe = seg(roi_img)
        ts.append(t)
        edges.append(fe.edge_rows)
        tops.append(fe.top)
        areas.append(fe.area)
        bar.update(1)

    try:
        for t, img in rest_rois:
            consume(t, img)
        rest_rois.clear()
        for t, fr in frames:
            consume(t, conv(fr))
    finally:
        bar.close()
    return _CameraTrack(
        cam.name,
        intr,
        pose,
        cam2container,
        roi,
        np.array(ts),
        np.stack(edges),
        np.array(tops, dtype=np.float64),
        np.array(areas),
        thr,
        info.fps,
        _grid(roi, step)[0],
        step,
    )


def _check_container(
    seg: Any,
    roi: NDArray[np.uint8],
    liquid: NDArray[np.bool_],
    background: NDArray[np.bool_],
    name: str,
) -> None:
    m, _ = seg.mask(roi)
    m = m > 0
    hit = float(m[liquid].mean()) if liquid.any() else 0.0
    spill = float(m[background].mean()) if background.any() else 1.0
    if hit < 0.8 or spill > 0.05:
        msg = (
            f"camera {name}: the liquid seen at rest does not match the container placed by "
            f"setup.yaml ({hit:.0%} of the expected liquid pixels found, {spill:.0%} of the "
            "expected background segmented as liquid); container not found"
        )
        raise CalibrationError(msg)


# ------------------------------------------------------------------ results


@dataclass(frozen=True)
class Measurement:
    """Sloshing height measured from two videos.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time of each sample on the left video's clock, from its first frame [s].
    eta : ndarray, shape (n,)
        Sloshing height of the peak above the rest level [m]; NaN only where
        ``flags`` says why.
    peak : ndarray, shape (n, 3)
        Peak point in the container frame [m].
    confidence : ndarray, shape (n,)
        Per-frame confidence in [0, 1].
    flags : list of str
        Per-frame flags joined by ``|`` (empty if none): ``left_gap``/``right_gap``
        (dropped frames next to this one), ``one_camera``, ``no_liquid``,
        ``few_points``; the outlier tests ``spike`` (inconsistent with the neighbouring
        frames, :mod:`sloshlab.vision.quality`) and ``cameras_disagree`` (the two
        cameras' single-camera fits disagree beyond their rest scatter): such frames
        have ``eta``, ``eta_u`` and ``peak`` NaN.
    method : str
        ``"model"``, ``"plane"`` or ``"thesis"``.
    sync_offset : float
        ``t_left - t_right`` used [s].
    sync_zscore : float
        Peak z-score of the audio correlation (NaN if the offset was given).
    rest_level : float
        Rest liquid height above the container bottom measured at rest [m].
    poses : dict
        ``MarkerPose`` per camera.
    info : dict
        Other diagnostics (crops, thresholds, dropped frames, ray gaps, ``quality``:
        the outlier masks, bounds and the calibration term of ``eta_u``).
    eta_u : ndarray, shape (n,)
        Standard uncertainty of ``eta`` [m]: the root sum of squares of the plane fit's
        propagated covariance (the ray gap / 2 for the thesis method), half the two
        cameras' disagreement (their typical disagreement where one camera is missing)
        and the marker reprojection error as a length at the container.
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    peak: NDArray[np.float64]
    confidence: NDArray[np.float64]
    flags: list[str]
    method: str
    sync_offset: float
    sync_zscore: float
    rest_level: float
    poses: dict[str, MarkerPose] = field(repr=False)
    info: dict[str, Any] = field(repr=False)
    eta_u: NDArray[np.float64] = field(repr=False, default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        if self.eta_u.shape != self.eta.shape:
            object.__setattr__(self, "eta_u", np.full(self.eta.shape, np.nan))

    @property
    def outliers(self) -> dict[str, int]:
        """Number of frames flagged by each outlier test (``spike``, ``cameras_disagree``)."""
        out = {}
        for key in ("spike", "cameras_disagree"):
            out[key] = sum(key in f.split("|") for f in self.flags)
        return out

    def filled(
        self, max_gap: float = 0.25
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(t, eta)`` on the regular camera clock, NaN samples interpolated linearly.

        The outlier frames (and any other NaN) inside the series are filled from their
        neighbours, so the clock stays regular for the model comparison; leading and
        trailing NaN samples are dropped.

        Parameters
        ----------
        max_gap : float
            Longest run of NaN samples that may be filled [s].

        Raises
        ------
        CalibrationError
            Fewer than two valid samples, or a hole longer than ``max_gap`` (the time
            named).
        """
        ok = np.flatnonzero(np.isfinite(self.eta))
        if ok.size < 2:
            msg = "the measurement has fewer than two valid heights"
            raise CalibrationError(msg)
        t = self.t[ok[0] : ok[-1] + 1]
        eta = self.eta[ok[0] : ok[-1] + 1]
        good = np.isfinite(eta)
        gaps = np.diff(t[good])
        if gaps.size and gaps.max() > max_gap:
            k = int(np.argmax(gaps))
            msg = (
                f"the measurement has no valid height for {gaps[k]:.3f} s after "
                f"t = {t[good][k]:.3f} s (more than {max_gap} s to fill)"
            )
            raise CalibrationError(msg)
        return t.copy(), np.interp(t, t[good], eta[good])

    def peak_eta(self) -> float:
        """Return the series' largest eta from unflagged-outlier frames [m] (NaN if none)."""
        ok = np.isfinite(self.eta)
        return float(self.eta[ok].max()) if ok.any() else float("nan")

    def to_csv(self, path: str | Path) -> None:
        """Write ``t,eta,eta_u,peak_x,peak_y,peak_z,confidence,flags`` (SI units: s, m)."""
        with Path(path).open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(
                [
                    "t",
                    "eta",
                    "eta_u",
                    "peak_x",
                    "peak_y",
                    "peak_z",
                    "confidence",
                    "flags",
                ]
            )
            for i in range(self.t.size):
                w.writerow(
                    [
                        f"{self.t[i]:.6f}",
                        _fmt(self.eta[i]),
                        _fmt(self.eta_u[i]),
                        _fmt(self.peak[i, 0]),
                        _fmt(self.peak[i, 1]),
                        _fmt(self.peak[i, 2]),
                        f"{self.confidence[i]:.3f}",
                        self.flags[i],
                    ]
                )

    def plot(self, path: str | Path) -> None:
        """Save a PNG of eta(t) [mm] with the low-confidence samples marked."""
        fig, ax = new_figure(
            2, 1, figsize=(9, 5), sharex=True, purpose="Measurement.plot"
        )
        ax[0].plot(self.t, self.eta * 1e3, lw=1)
        ax[0].fill_between(
            self.t,
            (self.eta - self.eta_u) * 1e3,
            (self.eta + self.eta_u) * 1e3,
            alpha=0.3,
            lw=0,
            label="± eta_u",
        )
        low = self.confidence < 0.5
        ax[0].plot(
            self.t[low], self.eta[low] * 1e3, "r.", ms=3, label="confidence < 0.5"
        )
        ax[0].set_ylabel("eta [mm]")
        ax[0].set_title(f"sloshing height ({self.method} method)")
        ax[0].legend(loc="upper right")
        ax[1].plot(self.t, self.confidence, lw=1)
        ax[1].set_ylabel("confidence")
        ax[1].set_xlabel("t [s]")
        fig.tight_layout()
        save_figure(fig, path, dpi=120)


def _fmt(x: float) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.6f}"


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
    shape: Literal["plane", "bessel"] = "bessel",
    transfer: Literal["srgb", "linear"] = "srgb",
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
    shape : {"bessel", "plane"}
        ``method="model"``: surface shape between the wall points (see
        :func:`~sloshlab.vision.surface.fit_planes`).
    transfer : {"srgb", "linear"}
        ``method="model"``: how the videos encode light (see
        :class:`~sloshlab.vision.segment.HsvThresholds`).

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

    if shape not in ("bessel", "plane") or transfer not in ("srgb", "linear"):
        msg = (
            f"shape must be 'bessel' or 'plane' and transfer 'srgb' or 'linear', got "
            f"{shape!r}, {transfer!r}"
        )
        raise ConfigError(msg)
    if edge_depth is not None and not (0.0 <= edge_depth < 0.05):
        msg = f"edge_depth must be in [0, 0.05) m, got {edge_depth!r}"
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
    L = _camera_pass(setup.left, setup, thresholds, progress, blob, edge, transfer)
    stage("right camera")
    Rt = _camera_pass(setup.right, setup, thresholds, progress, blob, edge, transfer)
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
            depth = _edge_depths(cams, spec, n_rest, info, shape)
        fit = fit_planes(
            cams,
            spec.radius,
            init=(spec.fill_height, 0.0, 0.0),
            depth=depth,
            shape=shape,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN: raised below
            rest = np.nanmedian(fit.coef[:n_rest], axis=0)
        if not np.all(np.isfinite(rest)):
            msg = "no liquid surface found in the rest frames"
            raise CalibrationError(msg)
        eta, peak = peak_from_planes(fit.coef, rest, spec.radius)
        # each camera alone, started from the joint fit: their disagreement is a
        # measure of the error and a per-frame consistency test
        init_c = np.where(np.isfinite(fit.coef), fit.coef, [spec.fill_height, 0.0, 0.0])
        eta_cam = []
        for k, c in enumerate(cams):
            f1 = fit_planes(
                [c],
                spec.radius,
                init=init_c,
                n_iter=3,
                depth=None if depth is None else [depth[k]],
                shape=shape,
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN: a NaN camera
                r1 = np.nanmedian(f1.coef[:n_rest], axis=0)
            eta_cam.append(
                peak_from_planes(f1.coef, r1, spec.radius)[0]
                if np.all(np.isfinite(r1))
                else np.full(n, np.nan)
            )
        cam_diff = eta_cam[0] - eta_cam[1]
        assert fit.cov is not None
        u_fit = plane_eta_uncertainty(fit.coef, fit.cov, rest, spec.radius)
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
    shape: Literal["plane", "bessel"],
) -> list[float]:
    """Return each camera's edge depth ``tau`` [m] (see :mod:`.edge_model`)."""
    from sloshlab.vision.edge_model import calibrate_depth

    cal = calibrate_depth(
        cams, spec.radius, (spec.fill_height, 0.0, 0.0), n_rest, shape=shape
    )
    info["edge_model"] = cal
    return [cal.depth for _ in cams]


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
