<!-- Replays a bag (colour + depth + camera_info on openni2 topics, raw or
     compressed) through the node.
     roslaunch cmhanet_ros replay.launch bag:=/abs/path/to.bag rviz:=true
     roslaunch cmhanet_ros replay.launch bag:=/abs/c.bag rgb_transport:=compressed depth_transport:=compressedDepth -->
<launch>
  <arg name="bag" doc="absolute path of the bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="delay" default="0.5" doc="seconds after the node has subscribed to the camera topics before playback starts"/>
  <arg name="camera" default="camera"/>
  <arg name="model" default="$(find cmhanet_ros)/models/cmhanet.pt" doc="the shipped network; model:=none = classical"/>
  <arg name="rviz" default="false"/>
  <arg name="config" default="$(find cmhanet_ros)/config/cmhanet.yaml"/>
  <arg name="frame_id" default="none" doc="none: the bag's colour camera frame (bags of a bare camera have no base_link)"/>
  <arg name="rgb_topic" default="/$(arg camera)/rgb/image_raw"/>
  <arg name="camera_info_topic" default="/$(arg camera)/rgb/camera_info"/>
  <arg name="depth_topic" default="/$(arg camera)/depth_registered/image_raw" doc="e.g. /camera/depth/image_raw for depth not registered to colour"/>
  <arg name="depth_info_topic" default="/$(arg camera)/depth/camera_info" doc="read only when depth is not registered to colour"/>
  <arg name="rgb_transport" default="raw" doc="raw | compressed (the bag holds rgb_topic/compressed)"/>
  <arg name="depth_transport" default="raw" doc="raw | compressedDepth (the bag holds depth_topic/compressedDepth)"/>
  <arg name="rgb_in_bag" value="$(eval arg('rgb_topic') + ('' if arg('rgb_transport') == 'raw' else '/' + arg('rgb_transport')))"/>
  <arg name="depth_in_bag" value="$(eval arg('depth_topic') + ('' if arg('depth_transport') == 'raw' else '/' + arg('depth_transport')))"/>
  <arg name="report" default="false" doc="print errors against the bag's ground truth, then shut down"/>
  <arg name="report_png" default=""/>
  <arg name="report_json" default=""/>
  <arg name="report_tum" default="none" doc="with report: PREFIX of the trajectories in TUM format (none: not written)"/>
  <arg name="report_tum_prefix" value="$(eval '' if arg('report_tum') == 'none' else arg('report_tum'))"/>
  <arg name="map_file" default="none" doc="a saved map's directory to localise in (none: a new map)"/>
  <arg name="save_map" default="none" doc="with report: DIRECTORY the node saves its map to (~save_map) at the end (none: not saved)"/>
  <arg name="save_map_path" value="$(eval '' if arg('save_map') == 'none' else arg('save_map'))"/>
  <arg name="output" default="screen" doc="node output: screen or log"/>
  <arg name="hold" default="0" doc="with report: seconds everything stays up after the report (make demo's RViz screenshot)"/>

  <param name="use_sim_time" value="true"/>
  <!-- Playback starts once the node subscribes to the camera topics (it loads in
       seconds, libtorch and the model included). Without a report the replay ends
       with the bag; with one, when the report is written. -->
  <node pkg="cmhanet_ros" type="play_when_subscribed.py" name="player" required="$(eval not arg('report'))"
        args="--topics $(arg rgb_in_bag) $(arg camera_info_topic) $(arg depth_in_bag)
              -- --clock -q -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <node if="$(arg report)" pkg="cmhanet_ros" type="replay_report.py" name="replay_report" required="true"
        output="screen" args="--png '$(arg report_png)' --json '$(arg report_json)' --bag '$(arg bag)' --rgb-topic '$(arg rgb_in_bag)' --model '$(arg model)' --hold $(arg hold) --tum '$(arg report_tum_prefix)' --save-map '$(arg save_map_path)'"/>

  <include file="$(find cmhanet_ros)/launch/cmhanet.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="frame_id" value="$(arg frame_id)"/>
    <arg name="rgb_topic" value="$(arg rgb_topic)"/>
    <arg name="camera_info_topic" value="$(arg camera_info_topic)"/>
    <arg name="depth_topic" value="$(arg depth_topic)"/>
    <arg name="depth_camera_info_topic" value="$(arg depth_info_topic)"/>
    <arg name="rgb_transport" value="$(arg rgb_transport)"/>
    <arg name="depth_transport" value="$(arg depth_transport)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="rviz_config" value="$(eval find('cmhanet_ros') + '/rviz/' + ('replay' if frame_id in ('', 'none') else 'cmhanet') + '.rviz')"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="map_file" value="$(arg map_file)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <!-- A bare camera's odom is its first optical frame (y down): lift the target
       ends of the correspondence lines along -y, "up" in that frame, as the
       config's +z does for a z-up base. -->
  <rosparam if="$(eval frame_id in ('', 'none'))" param="cmhanet/marker_target_offset">[0.0, -0.3, 0.0]</rosparam>
</launch>
