"""The campaign file: YAML, validated, with sweeps over any scalar key.

A campaign describes the lab's whole protocol for a set of test motions (see
``examples/campaigns/``)::

    name: validation-2024
    robot: smartsix                  # or racer5
    tool_offset_m: [0, 0, 0.08]      # TCP in the flange frame [m] (default: the robot's)
    container: {radius_m: 0.049, fill_height_m: 0.08}
    models: [NL2, P2, multimode]
    backend: sim                     # sim | ros1 | dds | none (plan only)
    safety_factor: 1.0               # test motions fail above v_max / safety_factor
    motions:
      - name: RD_2D_0.3m_6.3s_720deg
        ee_csv: motions/RD.csv       # the lab's relative EE format, relative to this file
        start_q_rad: [0.0, -0.1, -1.9, 0.0, -1.8, 3.14]   # or start: matrix2024
        measured: measured/RD_eta.csv  # optional
      - name: rd-fast
        family: rotdec               # a `sloshlab trajectory` family
        params: {theta: 450, d: 0.2, duration: 3.0}    # its names and units
    sweep:
      container.fill_height_m: [0.07, 0.08]

Every error is a :class:`~sloshlab.errors.ConfigError` naming the file, the key path,
the expected type and unit, and (for unknown keys) the nearest known key.
"""

from __future__ import annotations

import copy
import difflib
import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sloshlab._plausible import CONTAINER_LIMITS
from sloshlab.errors import ConfigError

__all__ = [
    "BACKENDS",
    "FAMILY_PARAMS",
    "Campaign",
    "MotionSpec",
    "SweepPoint",
    "expand_sweep",
    "load_campaign",
    "parse_campaign",
]

#: Execution backends of a campaign (``none``: plan only, predict from the commanded
#: motion -- a planning sweep that moves nothing).
BACKENDS = ("sim", "ros1", "dds", "none")

#: Parameters of each trajectory family: name -> (unit, required, default). The names and
#: units are those of ``sloshlab trajectory FAMILY --help`` (angles in degrees there).
FAMILY_PARAMS: dict[str, dict[str, tuple[str, bool, float | str | None]]] = {
    "rotdec": {
        "theta": ("deg", True, None),
        "d": ("m", True, None),
        "duration": ("s", False, 3.0),
        "idle": ("s", False, 1.002),
    },
    "translrotdec": {
        "theta": ("deg", True, None),
        "d": ("m", True, None),
        "ty": ("m", False, 1.0),
        "duration": ("s", False, 2.5),
        "idle": ("s", False, 1.002),
    },
    "lemniscate": {
        "duration": ("s", True, None),
        "size": ("m", False, 0.5),
        "yaw": ("deg", False, 900.0),
        "idle": ("s", False, 1.002),
    },
    "tilting": {
        "duration": ("s", True, None),
        "psi": ("deg", True, None),
        "ty": ("m", False, 1.0),
        "idle": ("s", False, 1.002),
    },
    "matrix": {"name": ("", True, None), "idle": ("s", False, 1.0)},
}

# Plausible ranges of SI quantities: a value outside is almost always a unit slip.
_RANGES = {
    "m": (1e-4, 5.0),
    # the one container rule of every reader and command (sloshlab._plausible)
    "radius_m": CONTAINER_LIMITS["radius"],
    "fill_height_m": CONTAINER_LIMITS["fill height"],
    "s": (0.0, 600.0),
    "deg": (-7200.0, 7200.0),
}

_TOP_KEYS = (
    "name",
    "robot",
    "tool_offset_m",
    "container",
    "models",
    "backend",
    "safety_factor",
    "move_duration_s",
    "settle_s",
    "residual_factor",
    "window_factor",
    "overrun",
    "motions",
    "sweep",
)
_MOTION_KEYS = (
    "name",
    "ee_csv",
    "family",
    "params",
    "start",
    "start_q_rad",
    "measured",
    "videos",
    "film",
    "shaped",
)
_CONTAINER_KEYS = ("radius_m", "fill_height_m")


@dataclass(frozen=True, slots=True)
class MotionSpec:
    """One test motion of a campaign (resolved; SI except the family parameters).

    Attributes
    ----------
    name : str
    ee_csv : Path or None
        The lab's relative EE CSV (absolute path after resolution).
    family : str or None
        A trajectory family (``rotdec``, ...), with ``params`` in its own units.
    params : dict
    start_q : tuple of float, shape (6,)
        Start configuration [rad].
    measured : Path or None
        Measured series (the lab's format or ``t,eta``).
    videos : dict of str to Path
        ``left``/``right`` videos of a real run (measured when present).
    film : bool
        On ``sim``: render both cameras, measure and compare (the virtual liquid).
    shaped : bool
        Also run the motion shaped by the exponential filter tuned to the container's
        first sloshing mode (thesis §3.3), as ``<name>+shaped``.
    """

    name: str
    ee_csv: Path | None
    family: str | None
    params: dict[str, Any]
    start_q: tuple[float, ...]
    measured: Path | None = None
    videos: dict[str, Path] = field(default_factory=dict)
    film: bool = False
    shaped: bool = False


@dataclass(frozen=True, slots=True)
class Campaign:
    """A validated campaign (one sweep point).

    Attributes
    ----------
    name : str
    path : Path or None
        The campaign file.
    robot : str
    tool_offset : tuple of float, shape (3,)
        TCP in the flange frame [m].
    radius, fill_height : float
        Container radius and static fill height [m].
    models : tuple of str
    backend : {"sim", "ros1", "dds"}
    safety_factor : float
        Test motions fail above ``v_max / safety_factor`` (warning above v_max/2).
    move_duration : float
        Requested duration of the generated joint moves [s] (stretched to v_max/2).
    settle : float
        Rest recorded after each test motion before the return move [s].
    residual_factor, window_factor : float
        Prediction tail and scored window, in motion durations (as ``validate``).
    overrun : {"stop", "warn"}
        The streamer's overrun policy on a robot backend (default ``"stop"``: a cycle
        more than 10 ms late brings the arm to rest; simulated time is never late).
    motions : tuple of MotionSpec
    raw : dict
        The campaign as a plain dict (for the resolved copy and the sweep).
    """

    name: str
    path: Path | None
    robot: str
    tool_offset: tuple[float, float, float]
    radius: float
    fill_height: float
    models: tuple[str, ...]
    backend: str
    safety_factor: float
    move_duration: float
    settle: float
    residual_factor: float
    window_factor: float
    overrun: str
    motions: tuple[MotionSpec, ...]
    raw: dict[str, Any]


@dataclass(frozen=True, slots=True)
class SweepPoint:
    """One point of the sweep grid: the swept values and the campaign they give."""

    index: int
    values: dict[str, Any]
    campaign: Campaign


def _where(src: str | Path | None) -> str:
    return f"{src}: " if src else ""


def _fail(src: str | Path | None, key: str, msg: str) -> ConfigError:
    return ConfigError(f"{_where(src)}{key}: {msg}")


def _unknown(
    src: str | Path | None, prefix: str, data: dict[str, Any], known: tuple[str, ...]
) -> None:
    for k in data:
        if k not in known:
            near = difflib.get_close_matches(str(k), known, n=1, cutoff=0.5)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            msg = f"unknown key{hint} (known keys: {', '.join(known)})"
            raise _fail(src, f"{prefix}{k}", msg)


def _number(
    src: str | Path | None,
    key: str,
    value: Any,
    unit: str,
    *,
    rng: tuple[float, float] | None = None,
    positive: bool = False,
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        msg = f"expected a number [{unit}], got {value!r} ({type(value).__name__})"
        raise _fail(src, key, msg)
    v = float(value)
    if not math.isfinite(v):
        msg = f"expected a finite number [{unit}], got {value!r}"
        raise _fail(src, key, msg)
    if positive and v <= 0:
        msg = f"expected a number > 0 [{unit}], got {v:g}"
        raise _fail(src, key, msg)
    if rng is not None and not (rng[0] <= v <= rng[1]):
        msg = (
            f"{v:g} {unit} is outside the plausible range [{rng[0]:g}, {rng[1]:g}] {unit}"
            " (a value in another unit, e.g. mm for m or deg for rad?)"
        )
        raise _fail(src, key, msg)
    return v


def _vector(
    src: str | Path | None,
    key: str,
    value: Any,
    n: int,
    unit: str,
    limit: float | None = None,
) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        msg = f"expected a list of {n} numbers [{unit}], got {value!r}"
        raise _fail(src, key, msg)
    out = tuple(_number(src, f"{key}[{i}]", v, unit) for i, v in enumerate(value))
    if limit is not None and any(abs(v) > limit for v in out):
        i = next(i for i, v in enumerate(out) if abs(v) > limit)
        msg = (
            f"{out[i]:g} {unit} is larger than {limit:g} {unit} in magnitude "
            "(degrees given for radians?)"
        )
        raise _fail(src, f"{key}[{i}]", msg)
    return out


def _path(src: str | Path | None, key: str, value: Any, base: Path) -> Path:
    if not isinstance(value, str) or not value:
        msg = f"expected a file path (relative to the campaign file), got {value!r}"
        raise _fail(src, key, msg)
    p = Path(value)
    p = p if p.is_absolute() else base / p
    if not p.is_file():
        msg = f"file {p} does not exist"
        raise _fail(src, key, msg)
    return p.resolve()


def _robot_defaults(name: str) -> tuple[Any, tuple[float, float, float]]:
    from sloshlab.robots import get_robot

    robot = get_robot(name)
    # The lab's tool comes from the robot data (``RobotModel.tool_offset``).
    t = tuple(float(v) for v in robot.tool_offset)
    return robot, (t[0], t[1], t[2])


def _motion(
    src: str | Path | None, i: int, m: Any, base: Path, robot: Any, backend: str
) -> MotionSpec:
    key = f"motions[{i}]"
    if not isinstance(m, dict):
        msg = f"expected a mapping with name and ee_csv or family, got {m!r}"
        raise _fail(src, key, msg)
    _unknown(src, f"{key}.", m, _MOTION_KEYS)
    name = m.get("name")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\[\]+=-]+", name):
        msg = f"expected a name of letters, digits and _.[]+=- , got {name!r}"
        raise _fail(src, f"{key}.name", msg)
    key = f"motions[{i}] ({name})"
    has_csv, has_family = "ee_csv" in m, "family" in m
    if has_csv == has_family:
        msg = "give exactly one of ee_csv (a file) or family + params"
        raise _fail(src, key, msg)
    ee_csv = _path(src, f"{key}.ee_csv", m["ee_csv"], base) if has_csv else None
    family = None
    params: dict[str, Any] = {}
    if has_family:
        family = m["family"]
        if family not in FAMILY_PARAMS:
            near = difflib.get_close_matches(str(family), list(FAMILY_PARAMS), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            msg = f"unknown family {family!r}{hint} (known: {', '.join(FAMILY_PARAMS)})"
            raise _fail(src, f"{key}.family", msg)
        given = m.get("params", {}) or {}
        if not isinstance(given, dict):
            msg = f"expected a mapping of parameters, got {given!r}"
            raise _fail(src, f"{key}.params", msg)
        table = FAMILY_PARAMS[family]
        _unknown(src, f"{key}.params.", given, tuple(table))
        for p, (unit, required, default) in table.items():
            if p not in given:
                if required:
                    msg = f"missing required parameter [{unit}] of family {family!r}"
                    raise _fail(src, f"{key}.params.{p}", msg)
                params[p] = default
                continue
            if unit == "":
                if not isinstance(given[p], str):
                    msg = f"expected a string, got {given[p]!r}"
                    raise _fail(src, f"{key}.params.{p}", msg)
                params[p] = given[p]
            else:
                params[p] = _number(
                    src,
                    f"{key}.params.{p}",
                    given[p],
                    unit,
                    rng=_RANGES.get(unit),
                    positive=p == "duration",
                )
    elif "params" in m:
        msg = "params belong to a family motion, not to an ee_csv one"
        raise _fail(src, f"{key}.params", msg)
    if "start_q_rad" in m and "start" in m:
        msg = "give start (a named configuration) or start_q_rad, not both"
        raise _fail(src, key, msg)
    if "start_q_rad" in m:
        start_q = _vector(
            src,
            f"{key}.start_q_rad",
            m["start_q_rad"],
            6,
            "rad",
            limit=2 * math.pi * 1.5,
        )
    else:
        start_name = m.get("start", _default_start(family, params))
        confs = robot.start_configurations
        if start_name not in confs:
            near = difflib.get_close_matches(str(start_name), list(confs), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            msg = (
                f"unknown start configuration {start_name!r} of the {robot.name}{hint} "
                f"(known: {', '.join(confs)}); or give start_q_rad"
            )
            raise _fail(src, f"{key}.start", msg)
        start_q = tuple(float(v) for v in confs[start_name])
    measured = (
        _path(src, f"{key}.measured", m["measured"], base)
        if m.get("measured")
        else None
    )
    videos: dict[str, Path] = {}
    if m.get("videos") is not None:
        v = m["videos"]
        if not isinstance(v, dict):
            msg = f"expected a mapping {{left: FILE, right: FILE}}, got {v!r}"
            raise _fail(src, f"{key}.videos", msg)
        _unknown(src, f"{key}.videos.", v, ("left", "right"))
        videos = {side: _path(src, f"{key}.videos.{side}", v[side], base) for side in v}
    film = m.get("film", False)
    if not isinstance(film, bool):
        msg = f"expected true or false, got {film!r}"
        raise _fail(src, f"{key}.film", msg)
    shaped = m.get("shaped", False)
    if not isinstance(shaped, bool):
        msg = f"expected true or false, got {shaped!r}"
        raise _fail(src, f"{key}.shaped", msg)
    if film and backend != "sim":
        msg = "film renders the virtual liquid and works on the sim backend only; give videos"
        raise _fail(src, f"{key}.film", msg)
    return MotionSpec(
        name=name,
        ee_csv=ee_csv,
        family=family,
        params=params,
        start_q=start_q,
        measured=measured,
        videos=videos,
        film=film,
        shaped=shaped,
    )


def _default_start(family: str | None, params: dict[str, Any]) -> str:
    """Return the start configuration a family is meant for (Smart SiX names)."""
    if family in ("rotdec", "translrotdec", "lemniscate", "tilting"):
        return family
    return "matrix2024"


def parse_campaign(
    data: Any, *, source: str | Path | None = None, base: str | Path | None = None
) -> Campaign:
    """Validate a campaign given as a mapping (the parsed YAML).

    Parameters
    ----------
    data : dict
        The campaign (see the module docstring).
    source : str or Path, optional
        Named in error messages (the file).
    base : str or Path, optional
        Folder that relative paths start from (default: the current folder).

    Returns
    -------
    Campaign

    Raises
    ------
    ConfigError
        Naming the file, the key path and the rule broken.
    """
    from sloshlab.robots import ROBOT_NAMES

    src = source
    if not isinstance(data, dict):
        msg = f"{_where(src)}expected a mapping of campaign keys, got {type(data).__name__}"
        raise ConfigError(msg)
    _unknown(src, "", data, _TOP_KEYS)
    base_dir = Path(base) if base is not None else Path.cwd()
    robot_name = data.get("robot", "smartsix")
    names = tuple(ROBOT_NAMES)
    if robot_name not in names:
        near = difflib.get_close_matches(str(robot_name), names, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        msg = f"unknown robot {robot_name!r}{hint} (known: {', '.join(names)})"
        raise _fail(src, "robot", msg)
    robot, tool_default = _robot_defaults(robot_name)
    tool = (
        _vector(src, "tool_offset_m", data["tool_offset_m"], 3, "m", limit=1.0)
        if "tool_offset_m" in data
        else tool_default
    )
    cont = data.get("container", {}) or {}
    if not isinstance(cont, dict):
        msg = f"expected a mapping {{radius_m: ..., fill_height_m: ...}}, got {cont!r}"
        raise _fail(src, "container", msg)
    _unknown(src, "container.", cont, _CONTAINER_KEYS)
    radius = _number(
        src,
        "container.radius_m",
        cont.get("radius_m", 0.049),
        "m",
        rng=_RANGES["radius_m"],
    )
    fill = _number(
        src,
        "container.fill_height_m",
        cont.get("fill_height_m", 0.08),
        "m",
        rng=_RANGES["fill_height_m"],
    )
    import sloshlab.sloshing as sloshing

    models = data.get("models", ["NL2", "P2", "multimode"])
    if isinstance(models, str):
        models = [models]
    if not isinstance(models, list) or not models:
        msg = f"expected a non-empty list of model names, got {models!r}"
        raise _fail(src, "models", msg)
    for i, mname in enumerate(models):
        if mname not in sloshing.MODEL_NAMES:
            near = difflib.get_close_matches(str(mname), sloshing.MODEL_NAMES, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            msg = f"unknown model {mname!r}{hint} (known: {', '.join(sloshing.MODEL_NAMES)})"
            raise _fail(src, f"models[{i}]", msg)
    if len(set(models)) != len(models):
        msg = f"each model once, got {models}"
        raise _fail(src, "models", msg)
    backend = data.get("backend", "sim")
    if backend not in BACKENDS:
        near = difflib.get_close_matches(str(backend), BACKENDS, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        msg = (
            f"unknown backend {backend!r}{hint} (expected one of {', '.join(BACKENDS)})"
        )
        raise _fail(src, "backend", msg)
    sf = _number(
        src, "safety_factor", data.get("safety_factor", 1.0), "-", rng=(0.5, 10.0)
    )
    move_T = _number(
        src, "move_duration_s", data.get("move_duration_s", 3.0), "s", rng=(0.1, 120.0)
    )
    settle = _number(src, "settle_s", data.get("settle_s", 1.0), "s", rng=(0.0, 60.0))
    resid = _number(
        src, "residual_factor", data.get("residual_factor", 1.0), "-", rng=(0.0, 20.0)
    )
    window = _number(
        src, "window_factor", data.get("window_factor", 1.5), "-", rng=(0.1, 20.0)
    )
    overrun = data.get("overrun", "stop")
    if overrun not in ("stop", "warn"):
        msg = f"expected 'stop' or 'warn' (the streamer's overrun policy), got {overrun!r}"
        raise _fail(src, "overrun", msg)
    motions = data.get("motions")
    if not isinstance(motions, list) or not motions:
        msg = "expected a non-empty list of motions"
        raise _fail(src, "motions", msg)
    specs = tuple(
        _motion(src, i, m, base_dir, robot, backend) for i, m in enumerate(motions)
    )
    seen: set[str] = set()
    for i, s in enumerate(specs):
        if s.name in seen:
            msg = f"motion name {s.name!r} is used twice; names must be unique"
            raise _fail(src, f"motions[{i}].name", msg)
        seen.add(s.name)
    name = data.get("name", Path(str(source)).stem if source else "campaign")
    if not isinstance(name, str):
        msg = f"expected a string, got {name!r}"
        raise _fail(src, "name", msg)
    return Campaign(
        name=name,
        path=Path(source) if source else None,
        robot=robot_name,
        tool_offset=(tool[0], tool[1], tool[2]),
        radius=radius,
        fill_height=fill,
        models=tuple(models),
        backend=backend,
        safety_factor=sf,
        move_duration=move_T,
        settle=settle,
        residual_factor=resid,
        window_factor=window,
        overrun=overrun,
        motions=specs,
        raw=copy.deepcopy(data),
    )


def load_campaign(path: str | Path) -> tuple[Campaign, list[SweepPoint]]:
    """Read and validate a campaign file and expand its sweep.

    Returns
    -------
    campaign : Campaign
        The campaign without the sweep applied.
    points : list of SweepPoint
        One per grid point (a single point without ``sweep``).

    Raises
    ------
    ConfigError
        A missing or unreadable file, bad YAML, or a rule broken (key path named).
    """
    from sloshlab._optional import require

    yaml = require("yaml", extra="campaign", purpose="sloshlab run")
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        msg = f"cannot read the campaign file {p}: {err.strerror or err}"
        raise ConfigError(msg) from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        msg = f"{p}: not valid YAML: {err}"
        raise ConfigError(msg) from err
    camp = parse_campaign(data, source=p, base=p.parent)
    return camp, expand_sweep(camp)


_PATH_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _split_key(key: str) -> list[str | int]:
    parts: list[str | int] = []
    for m in _PATH_TOKEN.finditer(key):
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
    return parts


def _set_key(data: dict[str, Any], key: str, value: Any, src: Path | None) -> None:
    parts = _split_key(key)
    node: Any = data
    for depth, part in enumerate(parts[:-1]):
        nxt = parts[depth + 1]
        if isinstance(node, list) and isinstance(part, str):
            # motions.NAME: select the motion by its name
            found = [m for m in node if isinstance(m, dict) and m.get("name") == part]
            if not found:
                msg = f"no motion named {part!r} to sweep"
                raise _fail(src, f"sweep.{key}", msg)
            node = found[0]
            continue
        try:
            child = node[part]
        except (KeyError, IndexError, TypeError):
            if (
                isinstance(node, dict)
                and isinstance(part, str)
                and not isinstance(nxt, int)
            ):
                node[part] = {}
                child = node[part]
            else:
                msg = f"the campaign has no {'.'.join(map(str, parts[: depth + 1]))} to sweep"
                raise _fail(src, f"sweep.{key}", msg) from None
        node = child
    last = parts[-1]
    if isinstance(node, dict):
        if isinstance(node.get(last), (dict, list)):
            msg = "sweeps apply to scalar keys only"
            raise _fail(src, f"sweep.{key}", msg)
        node[last] = value
    elif isinstance(node, list) and isinstance(last, int) and last < len(node):
        node[last] = value
    else:
        msg = "cannot set this key"
        raise _fail(src, f"sweep.{key}", msg)


def expand_sweep(campaign: Campaign) -> list[SweepPoint]:
    """Every point of the campaign's sweep grid, each validated as a campaign.

    The grid is the Cartesian product of the swept keys in file order; a key path is
    ``a.b.c``, ``motions[0].params.duration`` or ``motions.NAME.params.duration``.
    """
    sweep = campaign.raw.get("sweep")
    base = campaign.path.parent if campaign.path else None
    if not sweep:
        return [SweepPoint(0, {}, campaign)]
    src = campaign.path
    if not isinstance(sweep, dict):
        msg = f"expected a mapping of key path -> list of values, got {sweep!r}"
        raise _fail(src, "sweep", msg)
    keys = list(sweep)
    for k in keys:
        vals = sweep[k]
        if not isinstance(vals, list) or not vals:
            msg = f"expected a non-empty list of values, got {vals!r}"
            raise _fail(src, f"sweep.{k}", msg)
        if k.split(".")[0].split("[")[0] not in _TOP_KEYS or k.startswith("sweep"):
            first = k.split(".")[0].split("[")[0]
            near = difflib.get_close_matches(first, _TOP_KEYS, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            msg = f"unknown key {first!r}{hint}"
            raise _fail(src, f"sweep.{k}", msg)
    points: list[SweepPoint] = []
    for i, combo in enumerate(itertools.product(*(sweep[k] for k in keys))):
        # copy all but the sweep itself (copying its n values for each of the n points
        # made the expansion quadratic: 1.3 s of a 1,000-point sweep's start)
        data = copy.deepcopy({k: v for k, v in campaign.raw.items() if k != "sweep"})
        values = dict(zip(keys, combo, strict=True))
        for k, v in values.items():
            _set_key(data, k, v, src)
        where = f"{src} (sweep point {i}: {values})" if src else f"sweep point {i}"
        camp = parse_campaign(data, source=where, base=base)
        object.__setattr__(camp, "path", campaign.path)
        points.append(SweepPoint(i, values, camp))
    return points
