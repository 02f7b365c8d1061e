# mypy: disable-error-code="type-arg,assignment"
"""ROS 2 message types as Cyclone DDS IDL structs (imported only when DDS is used).

Type names follow rmw's mangling ``<pkg>::msg::dds_::<Name>_``; the layouts are the ROS 2
Humble/Jazzy definitions. No ``from __future__ import annotations`` here: cyclonedds
resolves the field annotations at run time.
"""

from dataclasses import dataclass, field

import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final

__all__ = ["Float64MultiArray_", "Header_", "JointState_", "MultiArrayDimension_",
           "MultiArrayLayout_", "Time_"]


@final
@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):  # noqa: N801
    """builtin_interfaces/msg/Time."""

    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@final
@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):  # noqa: N801
    """std_msgs/msg/Header."""

    stamp: Time_ = field(default_factory=Time_)
    frame_id: str = ""


@final
@dataclass
class JointState_(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):  # noqa: N801
    """sensor_msgs/msg/JointState."""

    header: Header_ = field(default_factory=Header_)
    name: t.sequence[str] = field(default_factory=list)
    position: t.sequence[t.float64] = field(default_factory=list)
    velocity: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)


@final
@dataclass
class MultiArrayDimension_(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):  # noqa: N801
    """std_msgs/msg/MultiArrayDimension."""

    label: str = ""
    size: t.uint32 = 0
    stride: t.uint32 = 0


@final
@dataclass
class MultiArrayLayout_(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):  # noqa: N801
    """std_msgs/msg/MultiArrayLayout."""

    dim: t.sequence[MultiArrayDimension_] = field(default_factory=list)
    data_offset: t.uint32 = 0


@final
@dataclass
class Float64MultiArray_(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):  # noqa: N801
    """std_msgs/msg/Float64MultiArray."""

    layout: MultiArrayLayout_ = field(default_factory=MultiArrayLayout_)
    data: t.sequence[t.float64] = field(default_factory=list)
