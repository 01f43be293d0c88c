<!-- cmhanet_ros registration beside a camera driver.
     roslaunch cmhanet_ros cmhanet.launch camera:=camera rviz:=true -->
<launch>
  <arg name="camera" default="camera" doc="camera namespace"/>
  <arg name="rgb_topic" default="/$(arg camera)/rgb/image_raw"/>
  <arg name="camera_info_topic" default="/$(arg camera)/rgb/camera_info"/>
  <arg name="depth_topic" default="/$(arg camera)/depth_registered/image_raw" doc="depth registered to colour, or depth in its own frame (then with depth_camera_info_topic and the depth -> colour transform on tf)"/>
  <arg name="depth_camera_info_topic" default="/$(arg camera)/depth/camera_info" doc="read only when depth is not registered to colour"/>
  <arg name="cloud_topic" default="/$(arg camera)/depth_registered/points" doc="used with subscribe_cloud:=true"/>
  <arg name="subscribe_cloud" default="false"/>
  <arg name="rgb_transport" default="raw" doc="raw | compressed: subscribes to rgb_topic/compressed"/>
  <arg name="depth_transport" default="raw" doc="raw | compressedDepth: subscribes to depth_topic/compressedDepth"/>
  <arg name="manager" default="cmhanet_manager" doc="nodelet manager to load into"/>
  <arg name="external_manager" default="false" doc="true: use a running manager (e.g. the driver's)"/>
  <arg name="model" default="$(find cmhanet_ros)/models/cmhanet.pt" doc="CMHANet TorchScript file (the shipped one); model:=none = classical FPFH"/>
  <arg name="config" default="$(find cmhanet_ros)/config/cmhanet.yaml"/>
  <arg name="map_file" default="none" doc="a saved map's directory (~save_map) to localise in; none = a new map"/>
  <arg name="frame_id" default="base_link" doc="the moving frame (REP 105); base_link needs base_link -> camera on tf; a camera frame (e.g. camera_link) for a hand-held camera; none = the colour image's frame"/>
  <arg name="rviz" default="false"/>
  <arg name="rviz_config" default="$(find cmhanet_ros)/rviz/cmhanet.rviz" doc="the view assumes a z-up odom (a base frame); rviz/replay.rviz for a bare camera"/>
  <arg name="node_name" default="cmhanet"/>
  <arg name="output" default="screen" doc="screen or log"/>

  <!-- OpenMP threads sleep when idle instead of spinning: the tracker and the
       global front end share the cores with each other and with the driver. -->
  <node unless="$(arg external_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="$(arg output)">
    <env name="OMP_WAIT_POLICY" value="PASSIVE"/>
  </node>

  <node pkg="nodelet" type="nodelet" name="$(arg node_name)"
        args="load cmhanet_ros/RegistrationNodelet $(arg manager)" output="$(arg output)">
    <rosparam command="load" file="$(arg config)"/>
    <param name="model" value="$(arg model)"/>
    <param name="map_file" value="$(arg map_file)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="subscribe_cloud" value="$(arg subscribe_cloud)"/>
    <param name="rgb/image_transport" value="$(arg rgb_transport)"/>
    <param name="depth/image_transport" value="$(arg depth_transport)"/>
    <remap from="rgb/image" to="$(arg rgb_topic)"/>
    <remap from="rgb/camera_info" to="$(arg camera_info_topic)"/>
    <remap from="depth/image" to="$(arg depth_topic)"/>
    <remap from="depth/camera_info" to="$(arg depth_camera_info_topic)"/>
    <remap from="cloud" to="$(arg cloud_topic)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="cmhanet_rviz"
        args="-d $(arg rviz_config)"/>
</launch>
