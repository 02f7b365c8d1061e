"""ROS 2 nodes of sloshlab (thin wrappers of sloshlab.execution.ros2)."""
