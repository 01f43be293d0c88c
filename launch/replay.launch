<!-- Replays a bag (rgb8 + 16UC1 depth + camera_info on openni2 topics) through the node.
     roslaunch cmhanet_ros replay.launch bag:=/abs/path/to.bag rviz:=true -->
<launch>
  <arg name="bag" doc="absolute path of the bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="delay" default="2.0" doc="seconds before playback starts, so the node is up"/>
  <arg name="camera" default="camera"/>
  <arg name="model" default=""/>
  <arg name="rviz" default="false"/>
  <arg name="config" default="$(find cmhanet_ros)/config/cmhanet.yaml"/>

  <param name="use_sim_time" value="true"/>
  <node pkg="rosbag" type="play" name="player" required="true"
        args="--clock -d $(arg delay) -r $(arg rate) $(arg bag)"/>

  <include file="$(find cmhanet_ros)/launch/cmhanet.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="config" value="$(arg config)"/>
  </include>
</launch>
