<!-- bench/soak.sh: the shipped bag looped at 3x through the registration nodelet in a manager. -->
<launch>
  <arg name="bag"/>
  <arg name="model" default=""/>
  <param name="use_sim_time" value="true"/>
  <node pkg="rosbag" type="play" name="player" args="--clock -q -l -r 3 -d 3 $(arg bag)"/>
  <node pkg="nodelet" type="nodelet" name="soak_manager" args="manager"/>
  <node pkg="nodelet" type="nodelet" name="cmhanet" args="load cmhanet_ros/RegistrationNodelet soak_manager">
    <rosparam command="load" file="$(find cmhanet_ros)/config/cmhanet.yaml"/>
    <param name="frame_id" value=""/>  <!-- a bare camera: the bag has no base frame -->
    <param name="model" value="$(arg model)"/>
    <param name="max_keyframes" value="100"/>
    <remap from="rgb/image" to="/camera/rgb/image_raw"/>
    <remap from="rgb/camera_info" to="/camera/rgb/camera_info"/>
    <remap from="depth/image" to="/camera/depth_registered/image_raw"/>
  </node>
</launch>
