"""ROS 1 nodes: the simulated driver, the CSV player and the two action servers.

Each ``run_*`` function is what one ``sloshlab`` subcommand (and one node of the catkin
package in ``ros/sloshlab_ros``) runs. The logic lives in the transport-independent
core (:mod:`.streamer`, :mod:`.driver`, :mod:`.jtc`, :mod:`.ee_action`); these
functions only connect it to rospy and actionlib.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ExecutionError, RosError
from sloshlab.execution.core import DRIVER_COMMAND_TOPIC, DRIVER_STATE_TOPIC, JointState
from sloshlab.execution.driver import DriverConfig, SimulatedDriver
from sloshlab.execution.streamer import DeadlineScheduler

__all__: list[str] = []


def _require_actionlib() -> Any:
    from sloshlab.execution.ros1_msgs import import_rospy

    import_rospy()
    try:
        import actionlib
    except ImportError as err:
        msg = "actionlib is missing; apt-get install python3-actionlib python3-actionlib-msgs"
        raise RosError(msg) from err
    return actionlib
