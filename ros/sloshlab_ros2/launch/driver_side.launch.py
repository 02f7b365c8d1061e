"""ROS 2 launch of the driver side: EE and FollowJointTrajectory action servers.

    ros2 launch sloshlab_ros2 driver_side.launch.py
    ros2 launch sloshlab_ros2 driver_side.launch.py controller:=comau_smartsix5_position_controller
    ros2 launch sloshlab_ros2 driver_side.launch.py params:=/path/my_cell.yaml

The nodes' options are ROS parameters from ``config/<robot>.yaml`` (``node:
ros__parameters: ...``), passed as ``parameters=[...]``; the launch arguments below add
to them. With ``controller`` set, the servers stream std_msgs/Float64MultiArray to
NAME/commands and read joint_states (a ros2_control ForwardCommandController, or the
MuJoCo robot of sloshlab.simulation); else they stream to the C4G driver's
comau_smart_six/joint_command. All names are relative: push the launch into a namespace
with ``PushRosNamespace`` or remap them.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description():
    share = Path(get_package_share_directory("sloshlab_ros2"))
    robot = LaunchConfiguration("robot")
    params = LaunchConfiguration("params")
    remaps = [
        ("comau_smart_six/joint_command", LaunchConfiguration("command_topic")),
        ("comau_smart_six/joint_states", LaunchConfiguration("state_topic")),
    ]
    common = {"controller": LaunchConfiguration("controller")}
    args = [
        DeclareLaunchArgument("robot", default_value="smartsix"),
        DeclareLaunchArgument(
            "params",
            default_value=PythonExpression(["'", str(share / "config"), "/' + '", robot, ".yaml'"]),
        ),
        DeclareLaunchArgument("controller", default_value=""),
        DeclareLaunchArgument("command_topic", default_value="comau_smart_six/joint_command"),
        DeclareLaunchArgument("state_topic", default_value="comau_smart_six/joint_states"),
        DeclareLaunchArgument("ee_action", default_value="execute_ee_trajectory"),
        DeclareLaunchArgument(
            "fjt_action", default_value="pos_joint_traj_controller/follow_joint_trajectory"
        ),
        DeclareLaunchArgument("tool_offset_m", default_value="[0.0, 0.0, 0.08]"),
    ]
    return LaunchDescription([
        *args,
        Node(package="sloshlab_ros2", executable="ee_action_server", name="ee_action_server",
             output="screen", remappings=remaps,
             parameters=[params, {**common, "action_name": LaunchConfiguration("ee_action"),
                                  "tool_offset_m": LaunchConfiguration("tool_offset_m")}]),
        Node(package="sloshlab_ros2", executable="fjt_action_server", name="fjt_action_server",
             output="screen", remappings=remaps,
             parameters=[params, {**common, "action_name": LaunchConfiguration("fjt_action")}]),
    ])
