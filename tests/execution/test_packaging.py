"""ROS packaging: manifests, launch files and vendored definitions stay consistent."""

from __future__ import annotations

import py_compile
import xml.etree.ElementTree as ET

from _exec_support import REPO

ROS = REPO / "ros"


def test_package_manifests():
    expected = {"sloshlab_ros": "catkin", "sloshlab_ros2": "ament_python"}
    for name, build in expected.items():
        root = ET.parse(ROS / name / "package.xml").getroot()
        assert root.get("format") == "3"
        assert root.findtext("name") == name
        if build == "catkin":
            assert root.findtext("buildtool_depend") == "catkin"
            assert (ROS / name / "COLCON_IGNORE").exists()
        else:
            assert root.find("export/build_type").text == build
            assert (ROS / name / "CATKIN_IGNORE").exists()


def test_interfaces_package_builds_with_catkin_and_ament():
    """One package for both: catkin_pkg evaluates its $ROS_VERSION conditions."""
    from catkin_pkg.package import parse_package

    d = ROS / "sloshlab_interfaces"
    assert not (d / "CATKIN_IGNORE").exists() and not (d / "COLCON_IGNORE").exists()
    want = {
        "1": ("catkin", {"catkin"}, {"message_runtime"}),
        "2": ("ament_cmake", {"ament_cmake", "rosidl_default_generators"}, set()),
    }
    for version, (build_type, tools, runtime) in want.items():
        pkg = parse_package(str(d))
        pkg.evaluate_conditions({"ROS_VERSION": version})
        assert pkg.get_build_type() == build_type
        assert {x.name for x in pkg.buildtool_depends if x.evaluated_condition} == tools
        execs = {x.name for x in pkg.exec_depends if x.evaluated_condition}
        assert runtime <= execs and "geometry_msgs" in execs
    cmake = (d / "CMakeLists.txt").read_text()
    assert "rosidl_generate_interfaces" in cmake and "add_action_files" in cmake
    # the one action file, and no other interface definitions
    assert sorted(p.name for p in (d / "action").iterdir()) == [
        "ExecuteEETrajectory.action"
    ]


def test_ros1_launch_files_are_roslaunch_xml_with_existing_nodes():
    for launch in (ROS / "sloshlab_ros" / "launch").glob("*.launch"):
        root = ET.parse(launch).getroot()
        assert root.tag == "launch"
        for node in root.iter("node"):
            assert node.get("pkg") == "sloshlab_ros"
            script = ROS / "sloshlab_ros" / "scripts" / node.get("type")
            assert script.is_file() and script.stat().st_mode & 0o111, script


def test_ros2_launch_and_nodes_compile(tmp_path):
    for f in (
        ROS / "sloshlab_ros2" / "launch" / "driver_side.launch.py",
        ROS / "sloshlab_ros2" / "sloshlab_ros2" / "nodes.py",
        ROS / "sloshlab_ros2" / "setup.py",
    ):
        py_compile.compile(str(f), cfile=str(tmp_path / (f.name + "c")), doraise=True)


def test_action_definition_is_the_vendored_one():
    vendored = (
        REPO
        / "src"
        / "sloshlab"
        / "data"
        / "ros"
        / "sloshlab_interfaces"
        / "action"
        / "ExecuteEETrajectory.action"
    )
    ros2 = ROS / "sloshlab_interfaces" / "action" / "ExecuteEETrajectory.action"
    assert vendored.read_text() == ros2.read_text()
    # the expanded ROS 1 messages carry the same goal, result and feedback fields
    goal, result, feedback = (
        part.strip().splitlines() for part in vendored.read_text().split("---")
    )
    from sloshlab.execution.ros1_msgs import action_messages, ros1_action_text

    msgs = action_messages(
        "ExecuteEETrajectory", ros1_action_text(vendored.read_text())
    )
    for part, name in ((goal, "Goal"), (result, "Result"), (feedback, "Feedback")):
        fields = [
            ln.replace("builtin_interfaces/Duration", "duration")
            for ln in part
            if ln and not ln.startswith("#")
        ]
        expanded = [
            ln
            for ln in msgs[f"ExecuteEETrajectory{name}"].splitlines()
            if ln and not ln.startswith("#")
        ]
        assert fields == expanded
