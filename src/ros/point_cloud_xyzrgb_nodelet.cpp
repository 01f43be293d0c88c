// cmhanet_ros/PointCloudXyzrgbNodelet: colour + registered depth -> organized
// XYZRGB cloud (like depth_image_proc/point_cloud_xyzrgb), with the same input
// checks as the registration nodelet. Running both in one manager passes the
// cloud between them without serialisation.
#include <message_filters/pass_through.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl_conversions/pcl_conversions.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <boost/bind/bind.hpp>
#include <limits>
#include <pluginlib/class_list_macros.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/frame_conversion.hpp"
#include "cmhanet_ros/input_gate.hpp"

namespace cmhanet_ros {

class PointCloudXyzrgbNodelet : public nodelet::Nodelet {
  using Image = sensor_msgs::Image;
  using Info = sensor_msgs::CameraInfo;
  using Policy = message_filters::sync_policies::ExactTime<Image, Info, Image>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    int queue = 5;
    getPrivateNodeHandle().param("queue_size", queue, queue);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points", 2);
    sync_ = std::make_unique<message_filters::Synchronizer<Policy>>(Policy(queue), rgb_in_, info_in_, depth_in_);
    sync_->registerCallback(boost::bind(&PointCloudXyzrgbNodelet::onImages, this, boost::placeholders::_1,
                                        boost::placeholders::_2, boost::placeholders::_3));
    rgb_sub_ =
        gate_.subscribe<Image>(nh, "rgb/image", queue, [this](const sensor_msgs::ImageConstPtr& m) { rgb_in_.add(m); });
    info_sub_ = gate_.subscribe<Info>(nh, "rgb/camera_info", queue,
                                      [this](const sensor_msgs::CameraInfoConstPtr& m) { info_in_.add(m); });
    depth_sub_ = gate_.subscribe<Image>(nh, "depth/image", queue,
                                        [this](const sensor_msgs::ImageConstPtr& m) { depth_in_.add(m); });
  }

 public:
  ~PointCloudXyzrgbNodelet() override {
    gate_.close();  // no input callback runs past here (input_gate.hpp)
    for (ros::Subscriber* s : {&rgb_sub_, &info_sub_, &depth_sub_}) s->shutdown();
  }

 private:
  void onImages(const sensor_msgs::ImageConstPtr& rgb, const sensor_msgs::CameraInfoConstPtr& info,
                const sensor_msgs::ImageConstPtr& depth) {
    if (cloud_pub_.getNumSubscribers() == 0) return;
    cmhanet::RgbdFrame frame;
    try {
      frame = toRgbdFrame(*rgb, *info, *depth);
    } catch (const cmhanet::InputError& e) {
      NODELET_WARN_THROTTLE(5.0, "no cloud for this frame: %s", e.what());
      return;
    }
    const auto& K = frame.depth_intrinsics;
    pcl::PointCloud<pcl::PointXYZRGB> cloud(frame.depth.cols, frame.depth.rows);
    cloud.is_dense = false;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int v = 0; v < frame.depth.rows; ++v) {
      for (int u = 0; u < frame.depth.cols; ++u) {
        const float z =
            frame.depth.type() == CV_16UC1 ? frame.depth.at<uint16_t>(v, u) * 0.001f : frame.depth.at<float>(v, u);
        auto& p = cloud(u, v);
        const cv::Vec3b c = frame.color.at<cv::Vec3b>(v, u);
        p.r = c[0];
        p.g = c[1];
        p.b = c[2];
        if (!(z > 0.f) || !std::isfinite(z)) {
          p.x = p.y = p.z = nan;
          continue;
        }
        p.x = static_cast<float>((u - K.cx) * z / K.fx);
        p.y = static_cast<float>((v - K.cy) * z / K.fy);
        p.z = z;
      }
    }
    sensor_msgs::PointCloud2 msg;
    pcl::toROSMsg(cloud, msg);
    msg.header = depth->header;
    msg.header.frame_id = rgb->header.frame_id;
    cloud_pub_.publish(msg);
  }

  InputGate gate_;
  ros::Subscriber rgb_sub_, info_sub_, depth_sub_;
  message_filters::PassThrough<Image> rgb_in_, depth_in_;
  message_filters::PassThrough<Info> info_in_;
  std::unique_ptr<message_filters::Synchronizer<Policy>> sync_;
  ros::Publisher cloud_pub_;
};

}  // namespace cmhanet_ros

PLUGINLIB_EXPORT_CLASS(cmhanet_ros::PointCloudXyzrgbNodelet, nodelet::Nodelet)
