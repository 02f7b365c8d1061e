cmake_minimum_required(VERSION 3.0.2)
project(sloshlab_ros)

# The nodes are thin wrappers of the Python package 'sloshlab' (pip install "sloshlab[ros]").
# sloshlab generates its two message packages (control_msgs where the workspace lacks it, and
# sloshlab_msgs/ExecuteEETrajectory) with genpy at first use from the definitions it ships,
# so nothing is generated here; this package installs the node scripts and launch files.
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
