<!-- bench/depth_image_proc/compare.sh: depth_image_proc/point_cloud_xyzrgb (Debian's library) beside
     cmhanet_ros/PointCloudXyzrgbNodelet in one manager, on the same bag. -->
<launch>
  <arg name="bag"/>
  <param name="use_sim_time" value="true"/>
  <node pkg="rosbag" type="play" name="player" args="--clock -d 4 --rate 0.5 $(arg bag)"/>
  <node pkg="nodelet" type="nodelet" name="manager" args="manager"/>
  <node pkg="nodelet" type="nodelet" name="dip" args="load depth_image_proc/point_cloud_xyzrgb manager">
    <remap from="rgb/image_rect_color" to="/camera/rgb/image_raw"/>
    <remap from="rgb/camera_info" to="/camera/rgb/camera_info"/>
    <remap from="depth_registered/image_rect" to="/camera/depth_registered/image_raw"/>
    <remap from="depth_registered/points" to="/dip/points"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="ours" args="load cmhanet_ros/PointCloudXyzrgbNodelet manager">
    <remap from="rgb/image" to="/camera/rgb/image_raw"/>
    <remap from="rgb/camera_info" to="/camera/rgb/camera_info"/>
    <remap from="depth/image" to="/camera/depth_registered/image_raw"/>
    <remap from="points" to="/ours/points"/>
  </node>
</launch>
