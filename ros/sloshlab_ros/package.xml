<?xml version="1.0"?>
<package format="3">
  <name>sloshlab_ros</name>
  <version>0.1.0</version>
  <description>
    ROS 1 nodes of sloshlab: the 500 Hz joint-trajectory player for the Comau Smart SiX C4G
    driver (/comau_smart_six/joint_command), a simulated driver, the thesis' end-effector
    trajectory action server and client, and a control_msgs/FollowJointTrajectory server with
    the ros2_control rules. The logic is the Python package sloshlab (pip install "sloshlab[ros]").
  </description>
  <maintainer email="sloshlab@example.org">sloshlab developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>sloshlab_interfaces</exec_depend>
  <exec_depend>roslaunch</exec_depend>
</package>
