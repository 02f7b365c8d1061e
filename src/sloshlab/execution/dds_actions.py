"""ROS 2 actions on the wire, over Cyclone DDS, without rclpy.

A ROS 2 action ``/<name>`` of type ``<pkg>/action/<Act>`` is, as rmw_cyclonedds_cpp puts
it on DDS, three services and two topics (:func:`action_topics`):

==============  =============================================  ===============================================
piece           DDS topics                                     DDS type (``<pkg>::action::dds_::<Act>_...``)
==============  =============================================  ===============================================
send_goal       ``rq/<name>/_action/send_goalRequest`` and     ``<Act>_SendGoal_Request_`` {goal_id, goal} /
                ``rr/<name>/_action/send_goalReply``           ``<Act>_SendGoal_Response_`` {accepted, stamp}
get_result      ``rq/.../get_resultRequest``, ``rr/...Reply``  ``<Act>_GetResult_Request_`` {goal_id} /
                                                               ``<Act>_GetResult_Response_`` {status, result}
cancel_goal     ``rq/.../cancel_goalRequest``, ``rr/...Reply`` ``action_msgs::srv::dds_::CancelGoal_Request_``
                                                               / ``CancelGoal_Response_``
feedback        ``rt/<name>/_action/feedback``                 ``<Act>_FeedbackMessage_`` {goal_id, feedback}
status          ``rt/<name>/_action/status``                   ``action_msgs::msg::dds_::GoalStatusArray_``
==============  =============================================  ===============================================

Every service request and reply starts with rmw_cyclonedds' ``cdds_request_header_t``
``{uint64 guid; int64 seq}`` (16 bytes after the 4-byte CDR encapsulation, so the body
keeps its alignment); a client picks replies by its guid and matches them by seq, and the
server copies the header of the request into its reply. Request writers and readers carry
``clientid=...;`` / ``serviceid=...;`` in their user data, as rmw_cyclonedds does, so that
a ROS 2 client sees the server as available and a server can wait for the client's reply
reader before it answers. QoS (rcl_action defaults): services and feedback reliable,
volatile, keep-last 10; status reliable, transient-local, keep-last 1.

Types: ``control_msgs/action/FollowJointTrajectory`` in its Humble/Jazzy layout and
``sloshlab_interfaces/action/ExecuteEETrajectory``, parsed from the vendored
definitions with rosbags and built as Cyclone IDL structs
(:class:`~sloshlab.execution._dds_types.IdlFactory`); the tests compare every request,
reply, feedback and status sample byte for byte with rosbags' CDR.

The servers (:class:`FollowJointTrajectoryDdsServer`, :class:`EETrajectoryDdsServer`)
execute goals with the same core as the ROS 1 ones (:mod:`.jtc` / :mod:`.ee_action` to
accept or reject, :func:`~sloshlab.execution.goal.execute_goal` to stream over the DDS
joint endpoints and check path, goal and goal-time tolerances): a bad goal is rejected
(``accepted = false``), an accepted one goes ACCEPTED -> EXECUTING -> SUCCEEDED /
CANCELED / ABORTED with the result's control_msgs (or ExecuteEETrajectory) code, feedback
at ``feedback_rate``, a cancel (CANCELING) decelerates the arm along the path to rest,
and a new goal preempts the running one (brought to rest and aborted first). A ROS 2 action server forgets rejected goals; this one also keeps the
rejection's error code and text and answers ``get_result`` for a rejected goal with status
UNKNOWN and that result, which :class:`DdsActionClient` uses to report why.

Not done: the participant publishes no ``ros_discovery_info``, so it does not show in
``ros2 node list`` (its action shows in ``ros2 action list``); interop with
rmw_fastrtps is impossible by design (it frames requests differently).

The code is split along its seams, and this module re-exports the public names:
:mod:`._dds_action_protocol` (names, types, CDR conversions, QoS, DDS entities),
:mod:`._dds_action_server` (the two servers) and :mod:`._dds_action_client` (the client
and the goal builders).
"""

from __future__ import annotations

from typing import Any

from sloshlab.execution._dds_action_client import (
    DdsActionClient,
    DdsActionOutcome,
    ee_goal,
    fjt_goal,
    send_ee_goal,
    send_fjt_goal,
)
from sloshlab.execution._dds_action_protocol import (  # the tests build samples with them
    CANCEL_ERROR_NONE,
    CANCEL_ERROR_REJECTED,
    CANCEL_ERROR_UNKNOWN_GOAL_ID,
    CANCEL_GOAL_TERMINATED,
    CANCEL_REQUEST_TYPE,
    CANCEL_RESPONSE_TYPE,
    DEFAULT_EE_ACTION,
    DEFAULT_FJT_ACTION,
    EE_ACTION_TYPE,
    FJT_ACTION_TYPE,
    STATUS_ABORTED,
    STATUS_ACCEPTED,
    STATUS_CANCELED,
    STATUS_CANCELING,
    STATUS_EXECUTING,
    STATUS_NAMES,
    STATUS_SUCCEEDED,
    STATUS_UNKNOWN,
    _duration_msg,  # noqa: F401
    _Entities,  # noqa: F401
    _time_msg,  # noqa: F401
    _uuid_msg,  # noqa: F401
    action_topics,
    action_type_names,
    factory,
    register_action,
    typestore,
)
from sloshlab.execution._dds_action_server import (
    EETrajectoryDdsServer,
    FollowJointTrajectoryDdsServer,
)

__all__ = [
    "CANCEL_ERROR_NONE",
    "CANCEL_ERROR_REJECTED",
    "CANCEL_ERROR_UNKNOWN_GOAL_ID",
    "CANCEL_GOAL_TERMINATED",
    "CANCEL_REQUEST_TYPE",
    "CANCEL_RESPONSE_TYPE",
    "DEFAULT_EE_ACTION",
    "DEFAULT_FJT_ACTION",
    "EE_ACTION_TYPE",
    "FJT_ACTION_TYPE",
    "STATUS_ABORTED",
    "STATUS_ACCEPTED",
    "STATUS_CANCELED",
    "STATUS_CANCELING",
    "STATUS_EXECUTING",
    "STATUS_NAMES",
    "STATUS_SUCCEEDED",
    "STATUS_UNKNOWN",
    "DdsActionClient",
    "DdsActionOutcome",
    "EETrajectoryDdsServer",
    "FollowJointTrajectoryDdsServer",
    "action_topics",
    "action_type_names",
    "ee_goal",
    "factory",
    "fjt_goal",
    "register_action",
    "ros1_compatible_api",
    "send_ee_goal",
    "send_fjt_goal",
    "typestore",
]


def ros1_compatible_api() -> Any:
    """Return the names of :mod:`.ros1_actions` that ``sloshlab action`` uses, served over DDS.

    ``DEFAULT_EE_NS``, ``DEFAULT_FJT_NS``, ``EETrajectoryServer(ns, robot, **kw)`` and
    ``FollowJointTrajectoryServer(ns, robot, **kw)`` (returned open), ``send_ee_goal(t,
    poses, *, ns, ...)`` and ``send_fjt_goal(t, q, *, joint_names, ns, ...)``, so that the
    command's ``--transport dds`` switches the module and nothing else.
    """
    from types import SimpleNamespace

    def ee_server(
        ns: str, robot_name: str = "smartsix", **kw: Any
    ) -> EETrajectoryDdsServer:
        srv = EETrajectoryDdsServer(ns, robot_name, **kw)
        srv.open()
        return srv

    def fjt_server(
        ns: str, robot_name: str = "smartsix", **kw: Any
    ) -> FollowJointTrajectoryDdsServer:
        srv = FollowJointTrajectoryDdsServer(ns, robot_name, **kw)
        srv.open()
        return srv

    def ee_client(
        t: Any, poses: Any, *, ns: str = DEFAULT_EE_ACTION, **kw: Any
    ) -> DdsActionOutcome:
        return send_ee_goal(t, poses, action=ns, **kw)

    def fjt_client(
        t: Any, q: Any, *, ns: str = DEFAULT_FJT_ACTION, **kw: Any
    ) -> DdsActionOutcome:
        return send_fjt_goal(t, q, action=ns, **kw)

    return SimpleNamespace(
        DEFAULT_EE_NS=DEFAULT_EE_ACTION,
        DEFAULT_FJT_NS=DEFAULT_FJT_ACTION,
        EETrajectoryServer=ee_server,
        FollowJointTrajectoryServer=fjt_server,
        send_ee_goal=ee_client,
        send_fjt_goal=fjt_client,
    )
