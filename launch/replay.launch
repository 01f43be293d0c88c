<!-- Replays a bag (rgb8 + 16UC1 depth + camera_info on openni2 topics) through the node.
     roslaunch cmhanet_ros replay.launch bag:=/abs/path/to.bag rviz:=true -->
<launch>
  <arg name="bag" doc="absolute path of the bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="delay" default="0.5" doc="seconds after the node has subscribed to the camera topics before playback starts"/>
  <arg name="camera" default="camera"/>
  <arg name="model" default="$(find cmhanet_ros)/models/cmhanet.pt" doc="the shipped network; model:=none = classical"/>
  <arg name="rviz" default="false"/>
  <arg name="config" default="$(find cmhanet_ros)/config/cmhanet.yaml"/>
  <arg name="frame_id" default="" doc="empty: the bag's camera frame (bags of a bare camera have no base_link)"/>
  <arg name="report" default="false" doc="print errors against the bag's ground truth, then shut down"/>
  <arg name="report_png" default=""/>
  <arg name="report_json" default=""/>
  <arg name="output" default="screen" doc="node output: screen or log"/>
  <arg name="hold" default="0" doc="with report: seconds everything stays up after the report (make demo's RViz screenshot)"/>

  <param name="use_sim_time" value="true"/>
  <!-- Playback starts once the node subscribes to the camera topics (it loads in
       seconds, libtorch and the model included). Without a report the replay ends
       with the bag; with one, when the report is written. -->
  <node pkg="cmhanet_ros" type="play_when_subscribed.py" name="player" required="$(eval not arg('report'))"
        args="--topics /$(arg camera)/rgb/image_raw /$(arg camera)/rgb/camera_info
              /$(arg camera)/depth_registered/image_raw -- --clock -q -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <node if="$(arg report)" pkg="cmhanet_ros" type="replay_report.py" name="replay_report" required="true"
        output="screen" args="--png '$(arg report_png)' --json '$(arg report_json)' --bag '$(arg bag)' --model '$(arg model)' --hold $(arg hold)"/>

  <include file="$(find cmhanet_ros)/launch/cmhanet.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="frame_id" value="$(arg frame_id)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="rviz_config" value="$(eval find('cmhanet_ros') + '/rviz/' + ('replay' if frame_id == '' else 'cmhanet') + '.rviz')"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <!-- A bare camera's odom is its first optical frame (y down): lift the target
       ends of the correspondence lines along -y, "up" in that frame, as the
       config's +z does for a z-up base. -->
  <rosparam if="$(eval frame_id == '')" param="cmhanet/marker_target_offset">[0.0, -0.3, 0.0]</rosparam>
</launch>
