<?xml version="1.0"?>
<!--
  The driver side of the lab's set-up (thesis §3.2.3): the (simulated) C4G driver and the
  two action servers that stream to it at 500 Hz.

    roslaunch sloshlab_ros driver_side.launch                       # everything simulated
    roslaunch sloshlab_ros driver_side.launch simulated_driver:=false   # the real C4G driver runs
    roslaunch sloshlab_ros driver_side.launch simulated_robot:=true     # the MuJoCo robot instead
        # of the kinematic driver (sloshlab simulate-robot in ROS 1 serve mode, issue 8)
    roslaunch sloshlab_ros driver_side.launch controller:=comau_smartsix5_position_controller
        # stream std_msgs/Float64MultiArray to a simulated robot's NAME/commands and read
        # joint_states (the thesis' Gazebo topics; the MuJoCo robot of sloshlab.simulation)
    roslaunch sloshlab_ros driver_side.launch params:=/path/my_cell.yaml
        # the nodes' ROS parameters from another file (the default: config/<robot>.yaml)

  The nodes' options are ROS parameters: config/<robot>.yaml is loaded with rosparam, one
  section per node (its private ~parameters). The names are relative, so the whole set-up
  can be pushed into a namespace (<include ns="cell1" .../> or ROS_NAMESPACE=/cell1), and the
  topic arguments are remappings.
-->
<launch>
  <arg name="robot" default="smartsix" doc="smartsix or racer5 (selects config/ROBOT.yaml)"/>
  <arg name="params" default="$(find sloshlab_ros)/config/$(arg robot).yaml"
       doc="the nodes' ROS parameters (rosparam YAML, one section per node)"/>
  <arg name="simulated_driver" default="true" doc="start sloshlab's simulated C4G driver"/>
  <arg name="simulated_robot" default="false" doc="start the MuJoCo robot (replaces the simulated driver)"/>
  <arg name="start" default="matrix2024" doc="simulated robot: initial configuration by name"/>
  <arg name="degrees" default="false" doc="the driver topics carry degrees (old driver)"/>
  <arg name="command_topic" default="comau_smart_six/joint_command" doc="remapping of the command topic"/>
  <arg name="state_topic" default="comau_smart_six/joint_states" doc="remapping of the state topic"/>
  <arg name="controller" default="" doc="if set, stream to NAME/commands instead of the driver"/>
  <arg name="ee_action" default="execute_ee_trajectory"/>
  <arg name="fjt_action" default="pos_joint_traj_controller/follow_joint_trajectory"/>
  <arg name="tool" default="0,0,0.08" doc="TCP offset in the flange frame x,y,z [m] (lab container: 80 mm)"/>

  <rosparam file="$(arg params)" command="load"/>
  <remap from="comau_smart_six/joint_command" to="$(arg command_topic)"/>
  <remap from="comau_smart_six/joint_states" to="$(arg state_topic)"/>

  <group if="$(arg simulated_driver)">
    <node unless="$(arg simulated_robot)" pkg="sloshlab_ros" type="driver_node"
          name="comau_smart_six_driver" output="screen" required="true">
      <param name="controller" value="$(arg controller)"/>
      <param name="topic_degrees" value="$(arg degrees)"/>
    </node>
  </group>

  <node if="$(arg simulated_robot)" pkg="sloshlab_ros" type="sim_robot_node" name="simulated_robot"
        output="screen" required="true" args="--robot $(arg robot) --start $(arg start)"/>

  <node pkg="sloshlab_ros" type="ee_action_server" name="ee_action_server" output="screen"
        args="--tool-offset-m $(arg tool)">
    <param name="action_name" value="$(arg ee_action)"/>
    <param name="controller" value="$(arg controller)"/>
    <param name="topic_degrees" value="$(arg degrees)"/>
  </node>

  <node pkg="sloshlab_ros" type="fjt_action_server" name="fjt_action_server" output="screen">
    <param name="action_name" value="$(arg fjt_action)"/>
    <param name="controller" value="$(arg controller)"/>
    <param name="topic_degrees" value="$(arg degrees)"/>
  </node>
</launch>
