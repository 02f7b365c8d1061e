# ROS 2 parameters of sloshlab's driver-side nodes for the Comau Smart SiX (the 2024 lab cell, thesis §3.2.3).
# ros2 launch sloshlab_ros2 driver_side.launch.py passes this file as parameters=[...];
# without rclpy: sloshlab driver --backend dds --ros-args --params-file THIS_FILE.
# Same keys as ros/sloshlab_ros/config/smartsix.yaml (ROS 1). SI units; the unit is in the name.
comau_smart_six_driver:
  ros__parameters:
    robot: smartsix
    rate_hz: 500.0
    deadline_ms: 50.0
fjt_action_server:
  ros__parameters:
    robot: smartsix
    overrun: stop
    max_lateness_ms: 10.0
    watchdog_ms: 100.0
    feedback_rate_hz: 50.0
ee_action_server:
  ros__parameters:
    robot: smartsix
    overrun: stop
    max_lateness_ms: 10.0
    watchdog_ms: 100.0
    feedback_rate_hz: 50.0
