"""The command sink, the feedback source and the health check of one transport.

One function for every user of a transport (the CSV player, the action servers of ROS 1,
ROS 2 and DDS): :func:`open_endpoints` takes the transport *module*
(:mod:`~sloshlab.execution.ros1`, :mod:`~sloshlab.execution.dds` or
:mod:`~sloshlab.execution.ros2`), so it imports none of them and a transport can use it
without an import cycle. :func:`transport_module` resolves a backend name.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

from sloshlab.errors import ConfigError
from sloshlab.execution.core import (
    DRIVER_COMMAND_TOPIC,
    DRIVER_STATE_TOPIC,
    JOINT_STATES_TOPIC,
    controller_commands_topic,
)

__all__ = ["BACKENDS", "Endpoints", "open_endpoints", "transport_module"]

#: Transport names: ROS 1 (Debian's rospy), ROS 2 topics over plain Cyclone DDS, rclpy.
BACKENDS = ("ros1", "dds", "ros2")


@dataclass(slots=True)
class Endpoints:
    """What :func:`open_endpoints` opened.

    Attributes
    ----------
    sink : JointCommandSink
        Receives the 500 Hz commands.
    source : JointStateSource
        The measured joint states.
    health : callable or None
        Streamer health check (ROS 1: the master monitor), None where the transport has
        none.
    closers : list
        Everything to ``close()`` afterwards, in order.
    """

    sink: Any
    source: Any
    health: Callable[[], str | None] | None
    closers: list[Any] = field(default_factory=list)

    def __iter__(self) -> Any:
        """Unpack as ``sink, source, health, closers``."""
        return iter((self.sink, self.source, self.health, self.closers))


def transport_module(backend: str) -> ModuleType:
    """Return the module of a backend name (``"ros1"``, ``"dds"``, ``"ros2"``).

    Raises
    ------
    ConfigError
        For an unknown name.
    """
    if backend not in BACKENDS:
        msg = f"unknown backend {backend!r}; expected one of {list(BACKENDS)}"
        raise ConfigError(msg)
    return importlib.import_module(f"sloshlab.execution.{backend}")


def open_endpoints(
    transport: ModuleType | Any,
    *,
    joint_names: Sequence[str],
    command_topic: str | None = None,
    state_topic: str | None = None,
    controller: str | None = None,
    degrees: bool = False,
) -> Endpoints:
    """Open the command publisher and the state subscriber of a driver or controller.

    Parameters
    ----------
    transport : module
        :mod:`sloshlab.execution.ros1`, ``.dds`` or ``.ros2`` (see
        :func:`transport_module`), or an object with the same endpoint classes (the
        rclpy ones bound to a component's node).
    joint_names : sequence of str
        The robot's joint names (the driver's JointState commands carry them).
    command_topic, state_topic : str, optional
        Override the default topics: the C4G driver's
        ``/comau_smart_six/joint_command`` and ``/comau_smart_six/joint_states``, or with
        ``controller`` the controller's ``/<controller>/commands`` and ``/joint_states``.
    controller : str, optional
        Stream std_msgs/Float64MultiArray to a ros2_control forward controller.
    degrees : bool, optional
        The driver's JointState topics carry degrees (the C4G driver's convention).

    Returns
    -------
    Endpoints

    Raises
    ------
    ConfigError
        ``degrees`` with a controller (its commands are radians by definition).
    """
    if controller is not None:
        cmd_topic = command_topic or controller_commands_topic(controller)
        st_topic = state_topic or JOINT_STATES_TOPIC
    else:
        cmd_topic = command_topic or DRIVER_COMMAND_TOPIC
        st_topic = state_topic or DRIVER_STATE_TOPIC
    if controller is not None and degrees:
        msg = "--topic-degrees applies to the driver's JointState topic, not to a controller's commands"
        raise ConfigError(msg)
    health: Callable[[], str | None] | None = None
    closers: list[Any] = []
    open_monitor = getattr(transport, "open_master_monitor", None)
    if open_monitor is not None:  # ROS 1: a lost master must stop the stream
        monitor = open_monitor()
        health = monitor.problem
        closers.append(monitor)
    source = transport.JointStateSubscriber(st_topic, degrees=degrees)
    sink: Any
    if controller is not None:
        sink = transport.CommandArrayPublisher(cmd_topic)
    else:
        sink = transport.JointStatePublisher(
            cmd_topic, tuple(joint_names), degrees=degrees
        )
    return Endpoints(sink, source, health, [*closers, source, sink])
