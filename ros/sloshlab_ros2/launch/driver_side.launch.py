"""ROS 2 launch of the driver side: EE and FollowJointTrajectory action servers.

    ros2 launch sloshlab_ros2 driver_side.launch.py
    ros2 launch sloshlab_ros2 driver_side.launch.py controller:=comau_smartsix5_position_controller

With ``controller`` set, the servers stream std_msgs/Float64MultiArray to /NAME/commands
and read /joint_states (a ros2_control ForwardCommandController, or the MuJoCo robot of
sloshlab.simulation); else they stream to the C4G driver's /comau_smart_six/joint_command.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _nodes(context, *args, **kwargs):
    get = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    common = ["--robot", get("robot"), "--overrun", get("overrun")]
    if get("controller"):
        common += ["--controller", get("controller")]
    else:
        common += ["--command-topic", get("command_topic"), "--state-topic", get("state_topic")]
    return [
        Node(package="sloshlab_ros2", executable="ee_action_server", name="ee_action_server",
             output="screen", arguments=[*common, "--name", get("ee_action"), "--tool", get("tool")]),
        Node(package="sloshlab_ros2", executable="fjt_action_server", name="fjt_action_server",
             output="screen", arguments=[*common, "--name", get("fjt_action")]),
    ]


def generate_launch_description():
    args = [
        DeclareLaunchArgument("robot", default_value="smartsix"),
        DeclareLaunchArgument("controller", default_value=""),
        DeclareLaunchArgument("command_topic", default_value="/comau_smart_six/joint_command"),
        DeclareLaunchArgument("state_topic", default_value="/comau_smart_six/joint_states"),
        DeclareLaunchArgument("ee_action", default_value="/execute_ee_trajectory"),
        DeclareLaunchArgument("fjt_action", default_value="/pos_joint_traj_controller/follow_joint_trajectory"),
        DeclareLaunchArgument("tool", default_value="0,0,0.08"),
        DeclareLaunchArgument("overrun", default_value="stop"),
    ]
    return LaunchDescription([*args, OpaqueFunction(function=_nodes)])
