cmake_minimum_required(VERSION 3.0.2)
project(sloshlab_ros)

# The nodes are thin wrappers of the Python package 'sloshlab' (pip install "sloshlab[ros]").
# The EE action is ../sloshlab_interfaces (built by catkin and by ament from one .action
# file); where the workspace lacks it (or control_msgs), sloshlab generates the ROS 1 classes
# with genpy at first use from the same definition, which it ships. This package installs
# the node scripts, launch files and the per-robot parameter files (config/<robot>.yaml).
find_package(catkin REQUIRED)

catkin_package()

catkin_install_python(PROGRAMS
  scripts/driver_node
  scripts/ee_action_server
  scripts/fjt_action_server
  scripts/joint_csv_player
  scripts/ee_action_client
  scripts/sim_robot_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
