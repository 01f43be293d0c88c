<!-- Intel RealSense (realsense2_camera) + cmhanet_ros, in the driver's nodelet manager.
     Needs realsense2_camera installed; driver:=false when the driver is started elsewhere. -->
<launch>
  <arg name="camera" default="camera"/>
  <arg name="driver" default="true"/>
  <arg name="model" default="$(find cmhanet_ros)/models/cmhanet.pt" doc="the shipped network; model:=none = classical"/>
  <arg name="rviz" default="false"/>

  <include if="$(arg driver)" file="$(find realsense2_camera)/launch/rs_camera.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="align_depth" value="true"/>
    <arg name="enable_sync" value="true"/>
  </include>

  <include file="$(find cmhanet_ros)/launch/cmhanet.launch">
    <arg name="rgb_topic" value="/$(arg camera)/color/image_raw"/>
    <arg name="camera_info_topic" value="/$(arg camera)/color/camera_info"/>
    <arg name="depth_topic" value="/$(arg camera)/aligned_depth_to_color/image_raw"/>
    <arg name="manager" value="/$(arg camera)/realsense2_camera_manager" if="$(arg driver)"/>
    <arg name="external_manager" value="$(arg driver)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
