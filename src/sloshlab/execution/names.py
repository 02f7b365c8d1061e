"""ROS names: relative names, namespaces, remapping and the ROS command-line arguments.

Every topic and action name of sloshlab is *relative* by default (``comau_smart_six/
joint_command``, ``joint_states``, ``pos_joint_traj_controller/follow_joint_trajectory``,
...): a name is resolved in the node's namespace, then the remapping rules apply, as a
ROS engineer expects. ROS 1 does this through rospy (``__ns:=/cell1``, ``from:=to``, read
by ``rospy.init_node``); the DDS transport has no rcl underneath, so this module applies
the ROS 2 rules itself (design article "Topic and Service name mapping to DDS", and
``rmw_cyclonedds``):

=====================  =========================================================
ROS 2 name             DDS topic name
=====================  =========================================================
topic ``/ns/name``     ``rt/ns/name``
service ``/ns/srv``    ``rq/ns/srvRequest`` and ``rr/ns/srvReply``
=====================  =========================================================

The command line takes both syntaxes, in any command (see :func:`split_ros_args`): ROS 1
``from:=to``, ``__ns:=/ns``, ``__name:=node``, ``_param:=value`` and ROS 2 ``--ros-args
-r from:=to -r __ns:=/ns -r __node:=node -p param:=value --params-file FILE [--]``.
:func:`configure` keeps them for the process (what ``rclpy.init(args=...)`` and
``rospy.init_node`` do with the process' arguments); :func:`resolve` applies them.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

from sloshlab.errors import ConfigError

__all__ = [
    "RosArgs",
    "RosNameError",
    "configure",
    "current",
    "dds_service_names",
    "dds_topic",
    "expand",
    "resolve",
    "split_ros_args",
    "validate_name",
]


class RosNameError(ConfigError):
    """A ROS name, namespace or remapping rule breaks the ROS naming rules."""


#: One name token: letters, digits and underscores, not starting with a digit.
_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_NAME = re.compile(rf"^(~(/{_TOKEN})*|~|/?{_TOKEN}(/{_TOKEN})*|/)$")
_NODE = re.compile(rf"^{_TOKEN}$")


def validate_name(name: str, *, what: str = "name") -> str:
    """Check ``name`` against the ROS naming rules and return it.

    Tokens are letters, digits and underscores and do not start with a digit; tokens are
    separated by single ``/``; a name does not end with ``/`` (except the root ``/``); ``~``
    (private) may stand only at the start.

    Raises
    ------
    RosNameError
        Naming ``what`` and the rule broken.
    """
    if not isinstance(name, str) or not _NAME.match(name):
        msg = (
            f"invalid ROS {what} {name!r}: expected tokens of letters, digits and "
            "underscores (not starting with a digit) separated by single '/', no trailing "
            "'/', '~' only at the start"
        )
        raise RosNameError(msg)
    return name


def _namespace(ns: str) -> str:
    ns = ns.strip()
    if not ns.startswith("/"):
        ns = "/" + ns
    if ns != "/":
        ns = ns.rstrip("/")
    validate_name(ns, what="namespace")
    return ns


def expand(name: str, namespace: str = "/", node_name: str | None = None) -> str:
    """Return the fully qualified form of ``name`` in ``namespace``.

    ``/a`` stays ``/a``; ``a/b`` in ``/ns`` is ``/ns/a/b``; ``~/p`` of node ``n`` in ``/ns``
    is ``/ns/n/p``.

    Examples
    --------
    >>> expand("joint_states", "/cell1")
    '/cell1/joint_states'
    >>> expand("~/alarms", "/cell1", "driver")
    '/cell1/driver/alarms'
    """
    validate_name(name)
    ns = _namespace(namespace)
    prefix = "" if ns == "/" else ns
    if name.startswith("/"):
        return name
    if name.startswith("~"):
        if node_name is None:
            msg = f"private name {name!r} needs a node name"
            raise RosNameError(msg)
        validate_name(node_name, what="node name")
        return f"{prefix}/{node_name}{name[1:]}"
    return f"{prefix}/{name}"


@dataclass(frozen=True, slots=True)
class RosArgs:
    """The ROS arguments of a process (both ROS 1 and ROS 2 syntax).

    Attributes
    ----------
    namespace : str or None
        ``__ns`` (None: not given; the node's default applies).
    node_name : str or None
        ``__node`` (ROS 2) or ``__name`` (ROS 1).
    remaps : tuple of (str, str)
        Remapping rules ``from -> to``, in the order given (the first match wins).
    params : tuple of (str, str)
        ``-p name:=value`` / ROS 1 ``_name:=value``, values as YAML text.
    params_files : tuple of str
        ``--params-file`` paths.
    ros1_tokens : tuple of str
        The ROS 1 tokens as given (``__log:=...`` included), for rospy.
    """

    namespace: str | None = None
    node_name: str | None = None
    remaps: tuple[tuple[str, str], ...] = ()
    params: tuple[tuple[str, str], ...] = ()
    params_files: tuple[str, ...] = ()
    ros1_tokens: tuple[str, ...] = field(default=())

    def ros1_argv(self) -> list[str]:
        """Return the arguments in rospy's syntax (``from:=to``, ``__ns:=``, ``__name:=``, ``_p:=``)."""
        out = list(self.ros1_tokens)
        keys = {t.split(":=", 1)[0] for t in out}
        if self.namespace is not None and "__ns" not in keys:
            out.append(f"__ns:={self.namespace}")
        if self.node_name is not None and "__name" not in keys:
            out.append(f"__name:={self.node_name}")
        for a, b in self.remaps:
            if a not in keys:
                out.append(f"{a}:={b}")
        for k, v in self.params:
            if f"_{k}" not in keys:
                out.append(f"_{k}:={v}")
        return out


def _rule(text: str, where: str) -> tuple[str, str]:
    if ":=" not in text:
        msg = f"{where}: expected FROM:=TO, got {text!r}"
        raise RosNameError(msg)
    a, b = text.split(":=", 1)
    if not a or not b:
        msg = f"{where}: expected FROM:=TO with both sides non-empty, got {text!r}"
        raise RosNameError(msg)
    return a, b


def split_ros_args(argv: Sequence[str]) -> tuple[RosArgs, list[str]]:
    """Split the ROS arguments off a command line.

    ROS 1: every token ``key:=value`` (``__ns``, ``__name``, ``__log``, ... are rospy's
    special keys; ``_p:=v`` sets the private parameter ``p``; anything else is a
    remapping ``from:=to``). ROS 2: from ``--ros-args`` up to ``--`` or the end, ``-r/--remap
    FROM:=TO`` (``__ns``, ``__node`` included), ``-p/--param NAME:=VALUE``,
    ``--params-file FILE``; ``--log-level LEVEL`` is accepted and ignored. Nothing after a
    plain ``--`` outside ``--ros-args`` is touched.

    Returns
    -------
    RosArgs, list of str
        The ROS arguments and the rest, in order.

    Raises
    ------
    RosNameError
        An unknown option inside ``--ros-args``, a rule without ``:=``, an invalid name.

    Examples
    --------
    >>> a, rest = split_ros_args(["driver", "--ros-args", "-r", "__ns:=/c1", "--", "-v"])
    >>> a.namespace, rest
    ('/c1', ['driver', '-v'])
    """
    ns: str | None = None
    node: str | None = None
    remaps: list[tuple[str, str]] = []
    params: list[tuple[str, str]] = []
    files: list[str] = []
    ros1: list[str] = []
    rest: list[str] = []
    toks = list(argv)
    i = 0
    passthrough = False

    def take(key: str, value: str, where: str) -> None:
        nonlocal ns, node
        if key == "__ns":
            ns = _namespace(value)
        elif key in ("__node", "__name"):
            if not _NODE.match(value):
                msg = f"{where}: invalid node name {value!r} (letters, digits, underscores)"
                raise RosNameError(msg)
            node = value
        elif key.startswith("__"):
            return  # rospy's __log, __ip, __hostname, __master: for rospy only
        else:
            validate_name(key, what=f"remapping source in {where}")
            validate_name(value, what=f"remapping target in {where}")
            remaps.append((key, value))

    while i < len(toks):
        tok = toks[i]
        i += 1
        if passthrough:
            rest.append(tok)
            continue
        if tok == "--":
            passthrough = True
            rest.append(tok)
            continue
        if tok == "--ros-args":
            while i < len(toks):
                opt = toks[i]
                i += 1
                if opt == "--":
                    break
                if opt == "--ros-args":
                    continue
                if opt in (
                    "-r",
                    "--remap",
                    "-p",
                    "--param",
                    "--params-file",
                    "--log-level",
                ):
                    if i >= len(toks):
                        msg = f"--ros-args: {opt} needs a value"
                        raise RosNameError(msg)
                    val = toks[i]
                    i += 1
                    if opt in ("-r", "--remap"):
                        a, b = _rule(val, f"--ros-args {opt}")
                        if ":" in a:  # node-specific rule node:from:=to
                            a = a.split(":", 1)[1]
                        take(a, b, f"--ros-args {opt} {val}")
                    elif opt in ("-p", "--param"):
                        params.append(_rule(val, f"--ros-args {opt}"))
                    elif opt == "--params-file":
                        files.append(val)
                    continue
                msg = (
                    f"--ros-args: unknown argument {opt!r}; this command knows -r/--remap, "
                    "-p/--param, --params-file and --log-level"
                )
                raise RosNameError(msg)
            continue
        if ":=" in tok and not tok.startswith("-"):
            key, value = _rule(tok, "ROS 1 argument")
            ros1.append(tok)
            if key.startswith("_") and not key.startswith("__"):
                params.append((key[1:], value))
            else:
                take(key, value, f"ROS 1 argument {tok}")
            continue
        rest.append(tok)
    return (
        RosArgs(ns, node, tuple(remaps), tuple(params), tuple(files), tuple(ros1)),
        rest,
    )


_CURRENT = RosArgs()


def configure(args: RosArgs) -> None:
    """Keep the process' ROS arguments (the ``sloshlab`` command line calls this)."""
    global _CURRENT  # noqa: PLW0603 -- one process, one set of ROS arguments, as rcl's
    _CURRENT = args


def current() -> RosArgs:
    """Return the process' ROS arguments (empty until :func:`configure`)."""
    return _CURRENT


def resolve(
    name: str,
    *,
    namespace: str | None = None,
    node_name: str | None = None,
    remaps: Sequence[tuple[str, str]] | None = None,
) -> str:
    """Resolve ``name`` as rcl does: expand it in the namespace, then remap.

    Both sides of a remapping rule are expanded in the same namespace, and the first rule
    whose source equals the expanded name wins; its target is expanded too.

    Parameters
    ----------
    name : str
        A relative, absolute or private ROS name.
    namespace, node_name, remaps : optional
        Default: the process' ROS arguments (:func:`current`); the namespace ``/``.

    Returns
    -------
    str
        The fully qualified name, e.g. ``/cell1/comau_smart_six/joint_command``.

    Examples
    --------
    >>> resolve("joint_states", namespace="/a", remaps=[("joint_states", "/b/js")])
    '/b/js'
    """
    cur = _CURRENT
    ns = namespace if namespace is not None else (cur.namespace or "/")
    node = node_name if node_name is not None else cur.node_name
    rules = cur.remaps if remaps is None else remaps
    full = expand(name, ns, node)
    for a, b in rules:
        if expand(a, ns, node) == full:
            return expand(b, ns, node)
    return full


def dds_topic(name: str) -> str:
    """Return the DDS topic of the ROS 2 topic ``name`` (resolved first): ``rt/<fully qualified>``.

    Examples
    --------
    >>> dds_topic("/joint_states")
    'rt/joint_states'
    """
    return "rt" + resolve(name)


def dds_service_names(name: str) -> tuple[str, str]:
    """Return the request and reply DDS topics of the ROS 2 service ``name`` (resolved first).

    Examples
    --------
    >>> dds_service_names("/arm/_action/send_goal")
    ('rq/arm/_action/send_goalRequest', 'rr/arm/_action/send_goalReply')
    """
    full = resolve(name)
    return f"rq{full}Request", f"rr{full}Reply"
