<?xml version="1.0"?>
<package format="3">
  <name>sloshlab_ros2</name>
  <version>0.1.0</version>
  <description>
    ROS 2 nodes of sloshlab: FollowJointTrajectory and end-effector trajectory action servers and
    the 500 Hz joint CSV player, streaming to /comau_smart_six/joint_command or to a
    ForwardCommandController's /NAME/commands. The logic is the Python package sloshlab.
  </description>
  <maintainer email="sloshlab@example.org">sloshlab developers</maintainer>
  <license>MIT</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>sloshlab_interfaces</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
