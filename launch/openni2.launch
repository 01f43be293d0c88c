<!-- OpenNI2 cameras (Kinect, Xtion; openni2_launch) + cmhanet_ros, in the driver's nodelet manager.
     Needs openni2_launch installed; driver:=false when the driver is started elsewhere. -->
<launch>
  <arg name="camera" default="camera"/>
  <arg name="driver" default="true"/>
  <arg name="model" default="$(find cmhanet_ros)/models/cmhanet.pt" doc="the shipped network; model:=none = classical"/>
  <arg name="rviz" default="false"/>
  <arg name="depth_registration" default="true"
       doc="false: the driver's own depth (camera_depth_optical_frame), coloured through the depth camera_info and tf"/>
  <arg name="depth" value="$(eval 'depth_registered' if depth_registration else 'depth')"/>

  <include if="$(arg driver)" file="$(find openni2_launch)/launch/openni2.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="depth_registration" value="$(arg depth_registration)"/>
  </include>

  <include file="$(find cmhanet_ros)/launch/cmhanet.launch">
    <arg name="rgb_topic" value="/$(arg camera)/rgb/image_raw"/>
    <arg name="camera_info_topic" value="/$(arg camera)/rgb/camera_info"/>
    <arg name="depth_topic" value="/$(arg camera)/$(arg depth)/image_raw"/>
    <arg name="depth_camera_info_topic" value="/$(arg camera)/depth/camera_info"/>
    <arg name="manager" value="/$(arg camera)/$(arg camera)_nodelet_manager" if="$(arg driver)"/>
    <arg name="external_manager" value="$(arg driver)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
