"""ament_python package of the sloshlab ROS 2 nodes (colcon build)."""

from setuptools import setup

package_name = "sloshlab_ros2"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", ["launch/driver_side.launch.py"]),
        ("share/" + package_name + "/config", ["config/smartsix.yaml", "config/racer5.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="sloshlab developers",
    maintainer_email="sloshlab@example.org",
    description="ROS 2 nodes of sloshlab (action servers, 500 Hz player)",
    license="MIT",
    entry_points={
        "console_scripts": [
            "fjt_action_server = sloshlab_ros2.nodes:fjt_action_server",
            "ee_action_server = sloshlab_ros2.nodes:ee_action_server",
            "joint_csv_player = sloshlab_ros2.nodes:joint_csv_player",
            "driver = sloshlab_ros2.nodes:driver",
            "driver_side = sloshlab_ros2.nodes:driver_side",
        ],
    },
)
