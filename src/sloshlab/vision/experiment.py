"""The experiment folder's ``setup.yaml``: cameras, marker, container (SI units).

See :mod:`sloshlab.vision.measure` for the file format; :func:`read_setup` checks every
key and names the file and the key of a bad value. :func:`container_frame` builds the
``container2marker`` transform from the container's bottom centre and axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import DataFileError

__all__ = [
    "CameraSetup",
    "ContainerSpec",
    "ExperimentSetup",
    "container_frame",
    "read_setup",
]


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
