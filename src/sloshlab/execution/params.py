"""ROS parameters of the nodes: one YAML per robot, the parameter server, the CLI flags.

A node's options are ROS parameters, as a ROS engineer expects, and the command-line
flags override them. Where a value comes from, highest first:

1. the command-line flag (``--deadline-ms 2``);
2. ``-p name:=value`` (ROS 2 syntax) or ``_name:=value`` (ROS 1 syntax);
3. ROS 1: the node's private parameters on the parameter server (``~name``: what a launch
   file's ``<rosparam file=... command="load"/>`` loads); DDS: the ``--params-file``
   YAML files (ROS 2 form ``node_name: {ros__parameters: {...}}``, ``/**`` for every
   node; the ROS 1 form ``node_name: {...}`` is read too), later files winning;
4. the default: the robot's data (joint names, limits) and the documented defaults.

Every key is checked: an unknown key is a :class:`~sloshlab.errors.ConfigError` naming
the file (or the parameter server) and the key, with a did-you-mean; a wrong type names
the key and the type expected.

The per-robot files are ``ros/sloshlab_ros/config/<robot>.yaml`` (ROS 1) and
``ros/sloshlab_ros2/config/<robot>.yaml`` (ROS 2).
"""

from __future__ import annotations

import argparse
import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sloshlab._optional import require
from sloshlab.errors import ConfigError

__all__ = [
    "DRIVER_PARAMS",
    "SERVER_PARAMS",
    "STREAM_PARAMS",
    "Param",
    "apply_params",
    "check_params",
    "read_params_file",
]


@dataclass(frozen=True, slots=True)
class Param:
    """One ROS parameter of a node and the command-line option it sets.

    Attributes
    ----------
    name : str
        The parameter name (``deadline_ms``); units are in the name where there are any.
    dest : str
        The argparse destination of the flag that overrides it.
    kind : str
        ``"float"``, ``"bool"``, ``"str"`` (an empty string means "not set"), ``"choice"``
        or ``"floats"`` (a list of numbers).
    default : Any
        The value when neither flag nor parameter gives one (None: the robot's data).
    choices : tuple of str
        For ``"choice"``.
    """

    name: str
    dest: str
    kind: str
    default: Any = None
    choices: tuple[str, ...] = ()


#: The simulated driver's parameters (``sloshlab driver``; node ``comau_smart_six_driver``).
DRIVER_PARAMS: tuple[Param, ...] = (
    Param("robot", "robot", "choice", "smartsix", ("smartsix", "racer5")),
    Param("rate_hz", "rate_hz", "float", 500.0),
    Param("deadline_ms", "deadline", "float", 50.0),
    Param("acceleration_limits", "acceleration_limits", "floats", None),
    Param("controller", "controller", "str", None),
    Param("command_topic", "command_topic", "str", None),
    Param("state_topic", "state_topic", "str", None),
    Param("alarm_topic", "alarm_topic", "str", "comau_smart_six/alarms"),
    Param("topic_degrees", "degrees", "bool", False),
)

#: The action servers' parameters (``sloshlab action ee-server`` / ``fjt-server``).
SERVER_PARAMS: tuple[Param, ...] = (
    Param("robot", "robot", "choice", "smartsix", ("smartsix", "racer5")),
    Param("action_name", "ns", "str", None),
    Param("controller", "controller", "str", None),
    Param("command_topic", "command_topic", "str", None),
    Param("state_topic", "state_topic", "str", None),
    Param("topic_degrees", "degrees", "bool", False),
    Param("overrun", "overrun", "choice", "stop", ("stop", "warn")),
    Param("max_lateness_ms", "max_lateness", "float", 10.0),
    Param("watchdog_ms", "watchdog", "float", 100.0),
    Param("feedback_rate_hz", "feedback_rate", "float", 50.0),
)


#: The CSV player's parameters (``sloshlab stream``; node ``joint_csv_player`` under
#: roslaunch, an anonymous ``sloshlab_stream`` otherwise).
STREAM_PARAMS: tuple[Param, ...] = (
    Param("controller", "controller", "str", None),
    Param("command_topic", "command_topic", "str", None),
    Param("state_topic", "state_topic", "str", None),
    Param("alarm_topic", "alarm_topic", "str", "comau_smart_six/alarms"),
    Param("topic_degrees", "topic_degrees", "bool", False),
    Param("overrun", "overrun", "choice", "stop", ("stop", "warn")),
    Param("max_lateness_ms", "max_lateness", "float", 10.0),
    Param("watchdog_ms", "watchdog", "float", 100.0),
    Param("goal_tolerance_rad", "goal_tolerance", "float", 0.01),
    Param("goal_time_s", "goal_time", "float", 0.6),
    Param("log", "log", "str", None),
)


def _unknown(where: str, data: Mapping[str, Any], known: Sequence[str]) -> None:
    for k in data:
        if k not in known:
            near = difflib.get_close_matches(str(k), list(known), n=1, cutoff=0.5)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            msg = f"{where}: unknown parameter {k!r}{hint} (known: {', '.join(known)})"
            raise ConfigError(msg)


def _convert(where: str, p: Param, v: Any) -> Any:
    bad = f"{where}: parameter {p.name!r} "
    if p.kind == "float":
        if (
            isinstance(v, bool)
            or not isinstance(v, int | float)
            or not math.isfinite(v)
        ):
            msg = bad + f"must be a finite number, got {v!r}"
            raise ConfigError(msg)
        return float(v)
    if p.kind == "bool":
        if not isinstance(v, bool):
            msg = bad + f"must be true or false, got {v!r}"
            raise ConfigError(msg)
        return v
    if p.kind == "floats":
        ok = isinstance(v, list) and all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
            for x in v
        )
        if not ok:
            msg = bad + f"must be a list of finite numbers, got {v!r}"
            raise ConfigError(msg)
        return [float(x) for x in v]
    if not isinstance(v, str):
        msg = bad + f"must be a string, got {v!r}"
        raise ConfigError(msg)
    if p.kind == "choice" and v not in p.choices:
        msg = bad + f"must be one of {list(p.choices)}, got {v!r}"
        raise ConfigError(msg)
    return v or None  # "" = not set (a launch file's empty argument)


def check_params(
    where: str, data: Mapping[str, Any], spec: Sequence[Param]
) -> dict[str, Any]:
    """Check a node's parameters against ``spec`` and convert them.

    Parameters
    ----------
    where : str
        What to name in an error (a file and node, or the parameter server namespace).
    data : mapping
        Parameter name -> value (as YAML loads it).
    spec : sequence of Param

    Returns
    -------
    dict
        Parameter name -> converted value.

    Raises
    ------
    ConfigError
        An unknown key (with a did-you-mean) or a value of the wrong type.
    """
    by_name = {p.name: p for p in spec}
    _unknown(where, data, list(by_name))
    return {k: _convert(where, by_name[k], v) for k, v in data.items()}


def read_params_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """Read the parameters of ``node_name`` from a ROS 2 (or ROS 1) parameter YAML.

    The ROS 2 form is ``node: {ros__parameters: {...}}`` (``/node``, ``/ns/node`` and
    ``/**`` match too); the ROS 1 form ``node: {...}`` (what ``rosparam load`` takes) is
    read the same way. Sections of other nodes are ignored.

    Returns
    -------
    dict
        The node's raw parameters (``/**`` first, the node's own section over it).

    Raises
    ------
    ConfigError
        A missing or unreadable file, or a file that is not a mapping of node sections.
    """
    yaml = require("yaml", extra="ros", purpose="ROS parameter files")

    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as err:
        msg = f"{p}: cannot read the parameter file ({err.strerror})"
        raise ConfigError(msg) from err
    except yaml.YAMLError as err:
        msg = f"{p}: not valid YAML ({err})"
        raise ConfigError(msg) from err
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        msg = f"{p}: expected a mapping of node names to their parameters"
        raise ConfigError(msg)
    out: dict[str, Any] = {}
    for key in sorted(doc, key=lambda k: k != "/**"):  # the wildcard first
        name = str(key)
        if name != "/**" and name.rsplit("/", 1)[-1] != node_name:
            continue
        section = doc[key]
        if isinstance(section, dict) and "ros__parameters" in section:
            extra = [k for k in section if k != "ros__parameters"]
            if extra:
                msg = (
                    f"{p}: {name}: unexpected key {extra[0]!r} next to ros__parameters"
                )
                raise ConfigError(msg)
            section = section["ros__parameters"]
        if section is None:
            continue
        if not isinstance(section, dict):
            msg = f"{p}: {name}: expected a mapping of parameters, got {section!r}"
            raise ConfigError(msg)
        out.update(section)
    return out


def _yaml_value(text: str) -> Any:
    yaml = require("yaml", extra="ros", purpose="ROS parameter values (-p name:=value)")

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_params(
    args: argparse.Namespace,
    spec: Sequence[Param],
    *,
    node_name: str,
    backend: str,
    anonymous: bool = False,
) -> dict[str, Any]:
    """Fill the options the command line left unset (None) from the node's parameters.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line; every ``Param.dest`` is None where no flag was given.
    spec : sequence of Param
    node_name : str
        The node whose parameters apply (ROS 1: this process' node is started under it
        unless ``__name:=`` renames it; DDS: the ``--params-file`` section).
    backend : str
        ``"ros1"`` (the parameter server) or ``"dds"`` (``--params-file`` and ``-p``).
    anonymous : bool, optional
        ROS 1: start the node under an anonymous name unless ``__name:=`` names it (the
        action servers, several of which may share a master; roslaunch names them).

    Returns
    -------
    dict
        The parameters that were used, by name (after conversion).

    Raises
    ------
    ConfigError
        An unknown parameter or a value of the wrong type, naming where it came from.
    """
    from sloshlab.execution import names

    ros = names.current()
    node = ros.node_name or node_name
    params: dict[str, Any] = {}
    if backend == "ros1":
        from sloshlab.execution import ros1

        full = ros1.init_node(node, anonymous=anonymous and ros.node_name is None)
        raw = ros1.private_params()
        params = check_params(f"parameter server {full}/", raw, spec)
    else:
        for f in ros.params_files:
            params.update(check_params(f"{f}: {node}", read_params_file(f, node), spec))
        cli = {k: _yaml_value(v) for k, v in ros.params}
        params.update(check_params(f"-p arguments of {node}", cli, spec))
    for p in spec:
        if getattr(args, p.dest, None) is None:
            value = params.get(p.name, p.default)
            setattr(args, p.dest, value)
    return params
