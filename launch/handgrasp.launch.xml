<?xml version="1.0"?>
<!-- The node suite with the one shared configuration:
       ros2 launch handgrasp_ros handgrasp.launch.xml [object:=<params file>] [rerun:=false] [rerun_save:=out.rrd]
                                                    [planner:=false]
     The demo (python -m handgrasp_ros.tools.demo) starts its processes from this file too
     (handgrasp_ros.tools.launch_file reads it), so the list of nodes is written once. -->
<launch>
  <arg name="params_file" default="$(find-pkg-share handgrasp_ros)/config/handgrasp.yaml"
       description="the suite's shared params file (/** section + one section per node)"/>
  <arg name="object" default="$(find-pkg-share handgrasp_ros)/config/handgrasp.yaml"
       description="params file with the object (its /** section: shape, size, radius, ..., position, orientation_rpy); default: the shared file's cup; e.g. config/object_box.yaml"/>
  <arg name="rerun" default="true" description="start rerun_node (true / false)"/>
  <arg name="rerun_save" default="''" description="rerun_node: .rrd file to write; '' (empty): serve a web viewer"/>
  <arg name="planner" default="true" description="start grasp_planner_node (true / false): plans contact_node's object on ~/plan"/>

  <node pkg="handgrasp_ros" exec="cable_node" name="cable_node" output="screen">
    <param from="$(var params_file)"/>
  </node>
  <node pkg="handgrasp_ros" exec="kinematics_node" name="kinematics_node" output="screen">
    <param from="$(var params_file)"/>
  </node>
  <node pkg="handgrasp_ros" exec="contact_node" name="contact_node" output="screen">
    <param from="$(var params_file)"/>
    <param from="$(var object)"/>
  </node>
  <node pkg="handgrasp_ros" exec="grasp_node" name="grasp_node" output="screen">
    <param from="$(var params_file)"/>
    <param from="$(var object)"/>
  </node>
  <node pkg="handgrasp_ros" exec="rerun_node" name="rerun_node" output="screen" if="$(var rerun)">
    <param from="$(var params_file)"/>
    <param from="$(var object)"/>
    <param name="save" value="$(var rerun_save)"/>
  </node>
  <node pkg="handgrasp_ros" exec="grasp_planner_node" name="grasp_planner_node" output="screen" if="$(var planner)">
    <param from="$(var params_file)"/>
    <param from="$(var object)"/>
  </node>
</launch>
