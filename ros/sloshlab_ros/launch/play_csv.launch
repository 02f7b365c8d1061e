<?xml version="1.0"?>
<!-- The thesis' CSV player as a node: roslaunch sloshlab_ros play_csv.launch csv:=/path/joints.csv -->
<launch>
  <arg name="csv" doc="joint trajectory CSV (t,q1..q6 or q1..q6) [rad]"/>
  <arg name="robot" default="smartsix"/>
  <arg name="degrees" default="false"/>
  <arg name="command_topic" default="comau_smart_six/joint_command" doc="remapping of the command topic"/>
  <arg name="state_topic" default="comau_smart_six/joint_states" doc="remapping of the state topic"/>
  <arg name="overrun" default="stop"/>
  <arg name="watchdog_ms" default="100.0" doc="abort when the newest joint state is older [ms]"/>
  <arg name="log" default="" doc="optional MCAP experiment log"/>
  <!-- the player's names are relative: remapped here, or pushed into a namespace -->
  <remap from="comau_smart_six/joint_command" to="$(arg command_topic)"/>
  <remap from="comau_smart_six/joint_states" to="$(arg state_topic)"/>
  <!-- options are the node's ROS parameters (~name; see 'sloshlab stream -h'), not flags -->
  <node pkg="sloshlab_ros" type="joint_csv_player" name="joint_csv_player" output="screen" required="true"
        args="$(arg csv) --robot $(arg robot)">
    <param name="topic_degrees" value="$(arg degrees)"/>
    <param name="overrun" value="$(arg overrun)"/>
    <param name="watchdog_ms" value="$(arg watchdog_ms)"/>
    <param name="log" value="$(arg log)"/>
  </node>
</launch>
