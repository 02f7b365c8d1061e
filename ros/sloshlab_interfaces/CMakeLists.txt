# sloshlab's interfaces (the thesis' ExecuteEETrajectory action), built by catkin (ROS 1)
# and by ament (ROS 2) from the same action/ExecuteEETrajectory.action. The file is
# written in ROS 2 syntax (builtin_interfaces/Duration); for catkin the one spelling that
# differs is rewritten to ROS 1's built-in 'duration' into the build folder, the same rule
# sloshlab's run-time generator applies (sloshlab.execution.ros1_msgs).
cmake_minimum_required(VERSION 3.8)
project(sloshlab_interfaces)

find_package(ros_environment REQUIRED QUIET)
set(ROS_VERSION $ENV{ROS_VERSION})

if(ROS_VERSION EQUAL 2)
  # === ROS 2 (ament) ===================================================================
  find_package(ament_cmake REQUIRED)
  find_package(rosidl_default_generators REQUIRED)
  find_package(builtin_interfaces REQUIRED)
  find_package(geometry_msgs REQUIRED)
  rosidl_generate_interfaces(${PROJECT_NAME}
    "action/ExecuteEETrajectory.action"
    DEPENDENCIES builtin_interfaces geometry_msgs)
  ament_export_dependencies(rosidl_default_runtime)
  ament_package()

elseif(ROS_VERSION EQUAL 1)
  # === ROS 1 (catkin) ==================================================================
  find_package(catkin REQUIRED COMPONENTS
    message_generation actionlib_msgs geometry_msgs std_msgs)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/action/ExecuteEETrajectory.action" _action)
  string(REPLACE "builtin_interfaces/Duration" "duration" _action "${_action}")
  set(_ros1_action_dir "${CMAKE_CURRENT_BINARY_DIR}/ros1_action")
  file(WRITE "${_ros1_action_dir}/ExecuteEETrajectory.action" "${_action}")
  add_action_files(DIRECTORY "${_ros1_action_dir}" FILES ExecuteEETrajectory.action)
  generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs std_msgs)
  catkin_package(CATKIN_DEPENDS message_runtime actionlib_msgs geometry_msgs std_msgs)

else()
  message(FATAL_ERROR "ROS_VERSION must be 1 or 2 (source a ROS setup file), got '${ROS_VERSION}'")
endif()
