"""A tray of containers carried by the robot, and their batched sloshing prediction.

A :class:`Tray` is a rigid plate attached to the robot's TCP. Each
:class:`TrayContainer` stands upright on it at its own position (the centre of the
container bottom, in the tray frame) and holds its own liquid (radius, fill height,
optionally identified ω and ζ) and its own limit η_lim. Every container is predicted
from **its own** motion: its pose is the tray pose composed with its offset,
``container2world = tray2world @ Translation(position)``, so that a yawing tray gives the
outer containers the centripetal and tangential accelerations a single centred cup
does not feel.

The tray frame is the TCP frame: its z axis is the containers' axis, its origin the
tray centre. The TCP itself sits ``tool_offset`` [m] from the flange (along the flange
z axis for a scalar).

YAML layout (SI units; mm only where the key says so)::

    tool_offset_m: 0.106          # flange -> tray centre, along the flange z [m]
                                   # (or a list of 3 numbers, the offset in the flange frame)
    containers:
      - name: c1
        position_m: [0.0813, 0.0813, 0.0]   # bottom centre in the tray frame [m]
        radius_m: 0.035
        fill_height_m: 0.049
        eta_lim_mm: 15                       # optional, per container
        omega_rad_s: 22.58                   # optional: identified mode-1 frequency
        zeta: 0.0067                         # optional: identified damping ratio
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._validation import check_transforms
from sloshlab.errors import ConfigError, ShapeError
from sloshlab.sloshing.container import Container
from sloshlab.sloshing.motion import ContainerMotion, motion_from_ee
from sloshlab.sloshing.predict import SloshResult, predict_batch

__all__ = [
    "Tray",
    "TrayContainer",
    "TrayPrediction",
    "container_poses",
    "lab_tray_2025",
    "load_tray",
    "predict_tray",
    "predict_trays",
    "tray_motions",
    "tray_motions_batch",
]

_CONTAINER_KEYS = {
    "name",
    "position_m",
    "radius_m",
    "fill_height_m",
    "eta_lim_mm",
    "omega_rad_s",
    "zeta",
}
_TRAY_KEYS = {"tool_offset_m", "containers", "name"}


def _finite(value: float, what: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        msg = f"{what} must be finite, got {value!r}"
        raise ConfigError(msg)
    return v


@dataclass(frozen=True, slots=True)
class TrayContainer:
    """One container on a tray.

    Attributes
    ----------
    name : str
        Label used in output columns (``eta_<name>``).
    position : tuple of 3 float
        Centre of the container bottom in the tray (TCP) frame [m].
    container : Container
        Liquid and container parameters (radius, fill height, ω, ζ, ...).
    eta_lim : float or None
        Largest admissible sloshing height of this container [m] (None: the
        optimiser's default).
    """

    name: str
    position: tuple[float, float, float]
    container: Container = field(default_factory=Container)
    eta_lim: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            msg = f"container name must be a non-empty string, got {self.name!r}"
            raise ConfigError(msg)
        if len(self.position) != 3:
            msg = f"container {self.name!r}: position needs 3 numbers [m], got {self.position!r}"
            raise ConfigError(msg)
        for i, v in enumerate(self.position):
            _finite(v, f"container {self.name!r}: position[{i}]")
        if not isinstance(self.container, Container):
            msg = f"container {self.name!r}: container must be a Container"
            raise ConfigError(msg)
        if self.eta_lim is not None and not (
            math.isfinite(self.eta_lim) and self.eta_lim > 0
        ):
            msg = (
                f"container {self.name!r}: eta_lim must be > 0 m, got {self.eta_lim!r}"
            )
            raise ConfigError(msg)

    @property
    def offset(self) -> NDArray[np.float64]:
        """Homogeneous ``container2tray`` transform, shape (4, 4)."""
        T = np.eye(4)
        T[:3, 3] = self.position
        return T


@dataclass(frozen=True, slots=True)
class Tray:
    """A rigid tray of upright containers on the robot's tool.

    Attributes
    ----------
    containers : tuple of TrayContainer
        At least one; names unique.
    tool_offset : tuple of 3 float
        Position of the tray centre (the TCP) in the flange frame [m].
    name : str
        Label of the tray.
    """

    containers: tuple[TrayContainer, ...]
    tool_offset: tuple[float, float, float] = (0.0, 0.0, 0.08)
    name: str = "tray"

    def __post_init__(self) -> None:
        if len(self.containers) == 0:
            msg = "a tray needs at least one container"
            raise ConfigError(msg)
        names = [c.name for c in self.containers]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            msg = (
                f"container names must be unique on a tray; repeated: {', '.join(dup)}"
            )
            raise ConfigError(msg)
        if len(self.tool_offset) != 3:
            msg = f"tool_offset needs 3 numbers [m], got {self.tool_offset!r}"
            raise ConfigError(msg)
        for i, v in enumerate(self.tool_offset):
            _finite(v, f"tool_offset[{i}]")

    @property
    def names(self) -> tuple[str, ...]:
        """Container names, in order."""
        return tuple(c.name for c in self.containers)

    @property
    def flange2tcp(self) -> NDArray[np.float64]:
        """TCP (tray centre) pose in the flange frame, shape (4, 4)."""
        T = np.eye(4)
        T[:3, 3] = self.tool_offset
        return T

    @classmethod
    def single(
        cls,
        container: Container,
        *,
        tool_offset: float = 0.08,
        eta_lim: float | None = None,
        name: str = "c1",
    ) -> Tray:
        """One container at the TCP (the layout of ``sloshlab predict``)."""
        return cls(
            containers=(TrayContainer(name, (0.0, 0.0, 0.0), container, eta_lim),),
            tool_offset=(0.0, 0.0, float(tool_offset)),
        )


def lab_tray_2025(*, eta_lim: float = 0.015) -> Tray:
    """Return the lab's 2025 multi-container tray (reference antisloshing.md §3.2).

    Four containers of R = 35 mm, liquid 49 mm (0.197 kg), on the tray diagonals at
    115 mm from its centre; tray/tool offset 0.106 m along the flange z. Which
    diagonal is container 1 is not documented; here c1..c4 are at azimuths 45°, 135°,
    225° and 315° of the tray (= flange) x axis.
    """
    r = 0.115 / math.sqrt(2.0)
    pos = ((r, r), (-r, r), (-r, -r), (r, -r))
    cs = tuple(
        TrayContainer(
            f"c{i + 1}",
            (x, y, 0.0),
            Container(radius=0.035, fill_height=0.049),
            eta_lim,
        )
        for i, (x, y) in enumerate(pos)
    )
    return Tray(containers=cs, tool_offset=(0.0, 0.0, 0.106), name="lab_2025")


def _get_float(d: dict[str, Any], key: str, where: str, *, positive: bool) -> float:
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float):
        msg = f"{where}: key {key!r} must be a number, got {v!r}"
        raise ConfigError(msg)
    f = float(v)
    if not math.isfinite(f) or (positive and f <= 0):
        rule = "a positive finite number" if positive else "finite"
        msg = f"{where}: key {key!r} must be {rule}, got {v!r}"
        raise ConfigError(msg)
    return f


def _get_vec3(v: Any, key: str, where: str) -> tuple[float, float, float]:
    if (
        not isinstance(v, list | tuple)
        or len(v) != 3
        or any(isinstance(x, bool) or not isinstance(x, int | float) for x in v)
    ):
        msg = f"{where}: key {key!r} must be a list of 3 numbers [m], got {v!r}"
        raise ConfigError(msg)
    out = tuple(float(x) for x in v)
    if not all(math.isfinite(x) for x in out):
        msg = f"{where}: key {key!r} holds a non-finite number: {v!r}"
        raise ConfigError(msg)
    return out[0], out[1], out[2]


def tray_from_dict(data: Any, *, source: str = "tray") -> Tray:
    """Build a :class:`Tray` from a parsed YAML/JSON mapping (see the module docstring).

    Raises
    ------
    ConfigError
        Naming ``source``, the container and the key that is missing or wrong.
    """
    if not isinstance(data, dict):
        msg = f"{source}: expected a mapping with keys 'tool_offset_m' and 'containers', got {type(data).__name__}"
        raise ConfigError(msg)
    unknown = sorted(set(data) - _TRAY_KEYS)
    if unknown:
        msg = f"{source}: unknown key(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(sorted(_TRAY_KEYS))}"
        raise ConfigError(msg)
    if "containers" not in data:
        msg = f"{source}: missing key 'containers' (a list of containers)"
        raise ConfigError(msg)
    items = data["containers"]
    if not isinstance(items, list) or not items:
        msg = f"{source}: key 'containers' must be a non-empty list, got {items!r}"
        raise ConfigError(msg)
    off = data.get("tool_offset_m", 0.08)
    if isinstance(off, list | tuple):
        tool_offset = _get_vec3(off, "tool_offset_m", source)
    else:
        tool_offset = (
            0.0,
            0.0,
            _get_float({"tool_offset_m": off}, "tool_offset_m", source, positive=False),
        )
    cs: list[TrayContainer] = []
    for i, item in enumerate(items):
        where = f"{source}: containers[{i}]"
        if not isinstance(item, dict):
            msg = f"{where} must be a mapping, got {item!r}"
            raise ConfigError(msg)
        unknown = sorted(set(item) - _CONTAINER_KEYS)
        if unknown:
            msg = f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(sorted(_CONTAINER_KEYS))}"
            raise ConfigError(msg)
        for key in ("position_m", "radius_m", "fill_height_m"):
            if key not in item:
                msg = f"{where}: missing key {key!r}"
                raise ConfigError(msg)
        name = str(item.get("name", f"c{i + 1}"))
        where = f"{source}: containers[{i}] ({name})"
        pos = _get_vec3(item["position_m"], "position_m", where)
        radius = _get_float(item, "radius_m", where, positive=True)
        fill = _get_float(item, "fill_height_m", where, positive=True)
        omega = (
            _get_float(item, "omega_rad_s", where, positive=True)
            if "omega_rad_s" in item
            else None
        )
        zeta = (
            _get_float(item, "zeta", where, positive=False) if "zeta" in item else None
        )
        eta_lim = (
            _get_float(item, "eta_lim_mm", where, positive=True) * 1e-3
            if "eta_lim_mm" in item
            else None
        )
        try:
            container = Container(
                radius=radius, fill_height=fill, omega=omega, zeta=zeta
            )
        except ConfigError as err:
            msg = f"{where}: {err}"
            raise ConfigError(msg) from err
        cs.append(TrayContainer(name, pos, container, eta_lim))
    try:
        return Tray(
            containers=tuple(cs),
            tool_offset=tool_offset,
            name=str(data.get("name", "tray")),
        )
    except ConfigError as err:
        msg = f"{source}: {err}"
        raise ConfigError(msg) from err


def load_tray(path: str | Path) -> Tray:
    """Read a tray YAML file (layout in the module docstring).

    Raises
    ------
    ConfigError
        Unreadable file, bad YAML, or a missing/invalid key (the message names the
        file, the container index and the key).
    MissingDependencyError
        PyYAML is not installed (``pip install "sloshlab[design]"``).
    """
    from sloshlab._optional import require

    yaml = require("yaml", extra="design", purpose="reading a tray file")
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        msg = f"cannot read tray file {p}: {err.strerror or err}"
        raise ConfigError(msg) from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        msg = f"{p}: not valid YAML: {err}"
        raise ConfigError(msg) from err
    return tray_from_dict(data, source=str(p))


def container_poses(tcp2world: npt.ArrayLike, tray: Tray) -> NDArray[np.float64]:
    """Pose of every container bottom centre, ``tcp2world @ container2tray``.

    Parameters
    ----------
    tcp2world : array-like, shape (n_steps, 4, 4)
        Tray (TCP) poses in the world frame [m].
    tray : Tray

    Returns
    -------
    ndarray, shape (n_containers, n_steps, 4, 4)
    """
    T = check_transforms(tcp2world, name="tcp2world")
    if T.ndim != 3:
        msg = f"Expected tcp2world with shape (n_steps, 4, 4), got {T.shape}"
        raise ShapeError(msg)
    offsets = np.stack([c.offset for c in tray.containers])
    return np.asarray(np.einsum("nij,cjk->cnik", T, offsets), dtype=np.float64)


def tray_motions(
    t: npt.ArrayLike, tcp2world: npt.ArrayLike, tray: Tray
) -> list[ContainerMotion]:
    """Model inputs of every container on the tray, each from its own pose.

    Parameters
    ----------
    t : array-like, shape (n_steps,)
        Uniform time [s].
    tcp2world : array-like, shape (n_steps, 4, 4)
        Tray (TCP) poses in the world frame (z up) [m].
    tray : Tray

    Returns
    -------
    list of ContainerMotion
        One per container, in tray order.
    """
    poses = container_poses(tcp2world, tray)
    return [motion_from_ee(t, poses[i]) for i in range(poses.shape[0])]


def tray_motions_batch(
    t: npt.ArrayLike,
    tcp2world: npt.ArrayLike,
    tray: Tray,
    *,
    window: int = 9,
    polyorder: int = 4,
) -> list[list[ContainerMotion]]:
    """:func:`tray_motions` for many tray motions on one time grid, vectorised.

    It computes what :func:`sloshlab.sloshing.motion_from_ee` computes for each
    container (the same Savitzky-Golay differentiation, yaw, tilt and twist-free frame
    definitions), in a few array calls instead of one per container and motion.

    Parameters
    ----------
    t : array-like, shape (n_steps,)
        Uniform time [s].
    tcp2world : array-like, shape (n_motions, n_steps, 4, 4)
        Tray (TCP) poses in the world frame (z up) [m]; not re-validated (the caller
        built them from forward kinematics).
    tray : Tray
    window, polyorder : int, optional
        As in :func:`sloshlab.sloshing.motion_from_ee`.

    Returns
    -------
    list of list of ContainerMotion
        ``[motion][container]``.
    """
    from scipy.signal import savgol_filter
    from scipy.spatial.transform import Rotation

    from sloshlab.sloshing.motion import _check_time, twist_free_frame

    tt = _check_time(t)
    T = np.asarray(tcp2world, dtype=np.float64)
    if T.ndim != 4 or T.shape[1:] != (tt.shape[0], 4, 4):
        msg = f"Expected tcp2world with shape (n_motions, {tt.shape[0]}, 4, 4), got {T.shape}"
        raise ShapeError(msg)
    B, n = T.shape[:2]
    dt = float((tt[-1] - tt[0]) / (n - 1))
    win = min(window, n if n % 2 else n - 1)
    if win <= polyorder:
        msg = f"too few samples ({n}) for a smooth derivative of order {polyorder}"
        raise ShapeError(msg)

    def d1d2(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        kw: dict[str, Any] = {"delta": dt, "axis": 1, "mode": "interp"}
        return (
            savgol_filter(x, win, polyorder, deriv=1, **kw),
            savgol_filter(x, win, polyorder, deriv=2, **kw),
        )

    R = T[:, :, :3, :3]
    offs = np.array([c.position for c in tray.containers])  # (C, 3)
    p = T[:, None, :, :3, 3] + np.einsum("bnij,cj->bcni", R, offs)  # (B, C, n, 3)
    acc = savgol_filter(
        p.reshape(B * len(offs), n, 3),
        win,
        polyorder,
        deriv=2,
        delta=dt,
        axis=1,
        mode="interp",
    ).reshape(p.shape)
    rel = R @ np.swapaxes(R[:, :1], -1, -2)
    quat = Rotation.from_matrix(rel.reshape(-1, 3, 3)).as_quat().reshape(B, n, 4)
    yaw = np.unwrap(2.0 * np.arctan2(quat[..., 2], quat[..., 3]), axis=1)
    a = R[..., :, 2]  # (B, n, 3)
    z = np.array([0.0, 0.0, 1.0])
    cross = np.cross(z, a)
    sn = np.linalg.norm(cross, axis=-1)
    k = np.argmax(sn, axis=1)
    axes = np.empty((B, 3))
    for b in range(B):
        ax = (
            cross[b, k[b]] / sn[b, k[b]]
            if sn[b, k[b]] > 1e-6
            else np.array([0.0, 1.0, 0.0])
        )
        ax = ax.copy()
        ax[2] = 0.0
        axes[b] = ax / np.linalg.norm(ax)
    x_m = np.cross(axes, z)
    tilt = np.unwrap(np.arctan2(np.einsum("bni,bi->bn", a, x_m), a[..., 2]), axis=1)
    # one filter call for yaw, tilt and the axis (the same per-series result as three)
    d1, d2 = d1d2(np.concatenate([yaw[..., None], tilt[..., None], a], axis=-1))
    yaw_rate, yaw_acc = d1[..., 0], d2[..., 0]
    tilt_rate, tilt_acc = d1[..., 1], d2[..., 1]
    a_rate, a_acc = d1[..., 2:], d2[..., 2:]
    frame, frame_rate, frame_acc = twist_free_frame(a, a_rate, a_acc, dt, axes)
    out: list[list[ContainerMotion]] = []
    for b in range(B):
        out.append(
            [
                ContainerMotion(
                    t=tt,
                    acc=acc[b, c],
                    yaw=yaw[b],
                    yaw_rate=yaw_rate[b],
                    yaw_acc=yaw_acc[b],
                    tilt=tilt[b],
                    tilt_rate=tilt_rate[b],
                    tilt_acc=tilt_acc[b],
                    tilt_axis=axes[b],
                    orientation=R[b],
                    frame=frame[b],
                    frame_rate=frame_rate[b],
                    frame_acc=frame_acc[b],
                )
                for c in range(len(offs))
            ]
        )
    return out


@dataclass(frozen=True, slots=True)
class TrayPrediction:
    """Predicted sloshing of every container of a tray for one motion.

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        Time [s].
    eta : ndarray, shape (n_steps, n_containers)
        Sloshing height of each container [m].
    names : tuple of str
        Container names (columns of ``eta``).
    model : str
        Model name.
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    names: tuple[str, ...]
    model: str

    @property
    def peaks(self) -> NDArray[np.float64]:
        """Largest height per container [m], shape (n_containers,)."""
        return np.asarray(np.nanmax(self.eta, axis=0), dtype=np.float64)


def predict_trays(
    motion_sets: Sequence[Sequence[ContainerMotion]],
    tray: Tray,
    model: str,
    *,
    containers: Sequence[Container] | None = None,
    **options: Any,
) -> list[TrayPrediction]:
    """Predict many tray motions at once (one batched call of the model).

    Parameters
    ----------
    motion_sets : sequence of sequences of ContainerMotion
        For each candidate motion, one :class:`ContainerMotion` per container (as
        returned by :func:`tray_motions`).
    tray : Tray
    model : str
        One of :data:`sloshlab.sloshing.MODEL_NAMES`.
    containers : sequence of Container, optional
        Replace the tray's liquids (same length as the tray), e.g. for a parameter
        sweep. Default: the tray's own.
    **options
        Passed to :func:`sloshlab.sloshing.predict_batch`.

    Returns
    -------
    list of TrayPrediction
    """
    n_c = len(tray.containers)
    cs = (
        list(containers)
        if containers is not None
        else [c.container for c in tray.containers]
    )
    if len(cs) != n_c:
        msg = f"containers override needs {n_c} entries (one per tray container), got {len(cs)}"
        raise ConfigError(msg)
    flat: list[ContainerMotion] = []
    for k, ms in enumerate(motion_sets):
        if len(ms) != n_c:
            msg = f"motion set {k} has {len(ms)} container motions; the tray has {n_c}"
            raise ConfigError(msg)
        flat.extend(ms)
    if not flat:
        return []
    results: list[SloshResult] = predict_batch(
        flat, cs * len(motion_sets), model, **options
    )
    out = []
    for k in range(len(motion_sets)):
        rs = results[k * n_c : (k + 1) * n_c]
        out.append(
            TrayPrediction(
                t=rs[0].t,
                eta=np.stack([r.eta for r in rs], axis=1),
                names=tray.names,
                model=model,
            )
        )
    return out


def predict_tray(
    t: npt.ArrayLike,
    tcp2world: npt.ArrayLike,
    tray: Tray,
    model: str,
    **options: Any,
) -> TrayPrediction:
    """Predict the sloshing of every container of a tray moved along ``tcp2world``.

    Examples
    --------
    >>> import numpy as np
    >>> from sloshlab.sloshing.tray import lab_tray_2025, predict_tray
    >>> t = np.arange(0, 2, 0.002)
    >>> T = np.tile(np.eye(4), (t.size, 1, 1))
    >>> T[:, 0, 3] = 0.1 * np.sin(t)        # a slow sway along x
    >>> pred = predict_tray(t, T, lab_tray_2025(), "L2")
    >>> pred.eta.shape, pred.names
    ((1000, 4), ('c1', 'c2', 'c3', 'c4'))
    """
    return predict_trays([tray_motions(t, tcp2world, tray)], tray, model, **options)[0]
