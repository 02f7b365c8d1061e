"""One streaming pass over one camera's video (private to :mod:`.measure`).

Marker pose, the crop from the container geometry projected into the camera, the HSV
thresholds calibrated on the rest frames, and the per-frame upper edge of the liquid in
each crop column (full-frame rows), collected in a :class:`_CameraTrack`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from sloshlab._progress import progress_bar
from sloshlab.errors import CalibrationError, DataFileError
from sloshlab.vision.cameras import CameraIntrinsics, MarkerPose
from sloshlab.vision.experiment import (
    CameraSetup,
    ContainerSpec,
    ExperimentSetup,
    container_frame,
)

if TYPE_CHECKING:
    from sloshlab.vision.video import VideoInfo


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
    info: VideoInfo | None = None,
) -> _CameraTrack:
    from sloshlab.vision.cameras import read_intrinsics
    from sloshlab.vision.video import iter_frames, probe_video

    intr = read_intrinsics(cam.intrinsics)
    # the caller's probe of this video, if it has one (each open probes the streams)
    info = probe_video(cam.video) if info is None else info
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
        FrameEdges,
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

    def consume(t: float, fe: FrameEdges) -> None:
        ts.append(t)
        edges.append(fe.edge_rows)
        tops.append(fe.top)
        areas.append(fe.area)
        bar.update(1)

    try:
        for t, img in rest_rois:
            consume(t, seg(img))
        rest_rois.clear()
        if seeds is not None:
            # only the pixels the edges depend on are converted (the same result)
            for t, fr in frames:
                consume(t, seg.segment(conv.crop(fr)))
        else:
            for t, fr in frames:
                consume(t, seg(conv(fr)))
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
