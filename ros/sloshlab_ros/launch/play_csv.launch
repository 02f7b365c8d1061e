<?xml version="1.0"?>
<!-- The thesis' CSV player as a node: roslaunch sloshlab_ros play_csv.launch csv:=/path/joints.csv -->
<launch>
  <arg name="csv" doc="joint trajectory CSV (t,q1..q6 or q1..q6) [rad]"/>
  <arg name="robot" default="smartsix"/>
  <arg name="degrees" default="false"/>
  <arg name="command_topic" default="comau_smart_six/joint_command" doc="remapping of the command topic"/>
  <arg name="state_topic" default="comau_smart_six/joint_states" doc="remapping of the state topic"/>
  <arg name="overrun" default="stop"/>
  <arg name="log" default="" doc="optional MCAP experiment log"/>
  <arg name="_deg" value="$(eval '--topic-degrees' if arg('degrees') else '')"/>
  <arg name="_log" value="$(eval ('--log ' + arg('log')) if arg('log') else '')"/>
  <!-- the player's names are relative: remapped here, or pushed into a namespace -->
  <remap from="comau_smart_six/joint_command" to="$(arg command_topic)"/>
  <remap from="comau_smart_six/joint_states" to="$(arg state_topic)"/>
  <node pkg="sloshlab_ros" type="joint_csv_player" name="joint_csv_player" output="screen" required="true"
        args="$(arg csv) --robot $(arg robot) --overrun $(arg overrun) $(arg _deg) $(arg _log)"/>
</launch>
