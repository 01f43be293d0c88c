<library path="lib/libcmhanet_nodelets">
  <class name="cmhanet_ros/RegistrationNodelet" type="cmhanet_ros::RegistrationNodelet" base_class_type="nodelet::Nodelet">
    <description>Synchronised RGB-D registration: tf odom -> camera, odometry, status, correspondences, keyframe services.</description>
  </class>
  <class name="cmhanet_ros/PointCloudXyzrgbNodelet" type="cmhanet_ros::PointCloudXyzrgbNodelet" base_class_type="nodelet::Nodelet">
    <description>Colour + registered depth to an organized XYZRGB cloud (the registration nodelet's `cloud` input).</description>
  </class>
</library>
