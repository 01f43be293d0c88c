#include <algorithm>
#include <boost/bind/bind.hpp>
#include <cmath>

#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/compressed_image.hpp"
#include "cmhanet_ros/frame_conversion.hpp"
#include "cmhanet_ros/registration_nodelet.hpp"

// The nodelet's inputs: raw or compressed images, camera_info and depth or a
// cloud, through the input gate into the synchroniser, then one Pending frame
// for the worker (the newest only).

namespace cmhanet_ros {

cmhanet::DecodeLimits RegistrationNodelet::decodeLimits(const std::string& topic) {
  cmhanet::DecodeLimits limits;
  limits.max_pixels = static_cast<uint64_t>(options_.max_image_pixels);
  std::lock_guard<std::mutex> lock(depth_info_mutex_);
  // Depth is registered to colour or has a camera_info of its own.
  if (topic != "rgb/image" && depth_info_ && depth_info_->width != 0)
    limits.expected_size = std::make_pair(depth_info_->width, depth_info_->height);
  else
    limits.expected_size = rgb_info_size_;
  return limits;
}

void RegistrationNodelet::subscribeImage(ros::NodeHandle& nh, const std::string& topic, const std::string& transport,
                                         ros::Subscriber& subscriber, message_filters::PassThrough<Image>& out,
                                         Decoder decode) {
  const int q = options_.topic_queue_size;
  if (transport == "raw") {
    subscriber = input_gate_.subscribe<Image>(nh, topic, q, [this, topic, &out](const sensor_msgs::ImageConstPtr& m) {
      monitor_.received(topic, m->header.stamp.toSec());
      out.add(m);
    });
    return;
  }
  // image_transport's naming: the transport after the resolved (remapped) base topic.
  const std::string name = nh.resolveName(topic) + "/" + transport;
  subscriber = input_gate_.subscribe<sensor_msgs::CompressedImage>(
      nh, name, q, [this, topic, name, &out, decode](const sensor_msgs::CompressedImageConstPtr& m) {
        monitor_.received(topic, m->header.stamp.toSec());
        sensor_msgs::ImagePtr image;
        try {
          image = decode(*m, name, decodeLimits(topic));
        } catch (const std::exception& e) {  // InputError; anything else must not reach the manager either
          NODELET_WARN_THROTTLE(5.0, "rejected frame: %s", e.what());
          publishFailure(m->header.stamp, e.what(), true);
          return;
        }
        out.add(image);
      });
}

template <typename Depth, typename DepthInput>
void RegistrationNodelet::subscribe(ros::NodeHandle& nh, DepthInput& depth_input) {
  const std::string depth_topic = options_.subscribe_cloud ? "cloud" : "depth/image";
  const int q = options_.topic_queue_size;
  subscribeImage(nh, "rgb/image", options_.rgb_transport, rgb_sub_, rgb_in_, &decodeCompressedColour);
  input_topics_ = {"rgb/image", "rgb/camera_info", depth_topic};
  info_sub_ = input_gate_.subscribe<Info>(nh, "rgb/camera_info", q, [this](const sensor_msgs::CameraInfoConstPtr& m) {
    monitor_.received("rgb/camera_info", m->header.stamp.toSec());
    if (m->width != 0) {
      std::lock_guard<std::mutex> lock(depth_info_mutex_);
      rgb_info_size_ = std::make_pair(m->width, m->height);
    }
    info_in_.add(m);
  });
  if constexpr (std::is_same_v<Depth, Image>) {
    subscribeImage(nh, depth_topic, options_.depth_transport, depth_sub_, depth_in_, &decodeCompressedDepth);
    // The depth camera's own model: used only when depth comes in a frame of its
    // own (not registered to colour). A camera's intrinsics do not change, so the
    // latest one is enough and it need not pass the synchroniser.
    depth_info_sub_ =
        input_gate_.subscribe<Info>(nh, "depth/camera_info", 2, [this](const sensor_msgs::CameraInfoConstPtr& m) {
          std::lock_guard<std::mutex> lock(depth_info_mutex_);
          depth_info_ = m;
        });
  } else {
    cloud_sub_ = input_gate_.subscribe<Cloud>(nh, depth_topic, q,
                                              [this, depth_topic](const sensor_msgs::PointCloud2ConstPtr& m) {
                                                monitor_.received(depth_topic, m->header.stamp.toSec());
                                                cloud_in_.add(m);
                                              });
  }

  auto connect = [&](auto& sync) {
    if constexpr (std::is_same_v<Depth, Image>)
      sync->registerCallback(boost::bind(&RegistrationNodelet::onImages, this, boost::placeholders::_1,
                                         boost::placeholders::_2, boost::placeholders::_3));
    else
      sync->registerCallback(boost::bind(&RegistrationNodelet::onCloud, this, boost::placeholders::_1,
                                         boost::placeholders::_2, boost::placeholders::_3));
  };
  const int sq = options_.sync_queue_size;
  if (options_.approx_sync) {
    auto sync = std::make_shared<message_filters::Synchronizer<Approx<Depth>>>(Approx<Depth>(sq), rgb_in_, info_in_,
                                                                               depth_input);
    if (options_.approx_sync_max_interval > 0.0)
      sync->setMaxIntervalDuration(ros::Duration(options_.approx_sync_max_interval));
    connect(sync);
    synchronizer_ = sync;
  } else {
    auto sync =
        std::make_shared<message_filters::Synchronizer<Exact<Depth>>>(Exact<Depth>(sq), rgb_in_, info_in_, depth_input);
    connect(sync);
    synchronizer_ = sync;
  }
}

void RegistrationNodelet::onImages(const sensor_msgs::ImageConstPtr& rgb, const sensor_msgs::CameraInfoConstPtr& info,
                                   const sensor_msgs::ImageConstPtr& depth) {
  std::optional<DepthCamera> depth_camera;
  if (!depth->header.frame_id.empty() && depth->header.frame_id != rgb->header.frame_id) {
    std::string waiting;
    depth_camera = depthCamera(rgb->header.frame_id, depth->header.frame_id, waiting);
    if (!waiting.empty()) {
      // Not bad input: the depth camera's model or place is on its way (start-up).
      NODELET_WARN_THROTTLE(5.0, "%s", waiting.c_str());
      publishFailure(rgb->header.stamp, waiting, false);
      return;
    }
  }
  const std::string& points_frame = depth_camera ? depth->header.frame_id : rgb->header.frame_id;
  acceptFrame(rgb->header, depth->header.stamp.toSec(), depth->header.frame_id, points_frame,
              [&] { return toRgbdFrame(*rgb, *info, *depth, depth_camera ? &*depth_camera : nullptr); });
}

std::optional<DepthCamera> RegistrationNodelet::depthCamera(const std::string& rgb_frame,
                                                            const std::string& depth_frame, std::string& waiting) {
  DepthCamera camera;
  {
    std::lock_guard<std::mutex> lock(depth_info_mutex_);
    if (!depth_info_) {
      const std::string topic = getNodeHandle().resolveName("depth/camera_info");
      if (depth_info_sub_.getNumPublishers() > 0)
        waiting = "depth is in '" + depth_frame + "', colour in '" + rgb_frame + "': waiting for the first " + topic;
      else
        NODELET_WARN_THROTTLE(30.0, "depth is in '%s', colour in '%s', and nothing publishes %s", depth_frame.c_str(),
                              rgb_frame.c_str(), topic.c_str());
      return std::nullopt;
    }
    camera.info = *depth_info_;
  }
  // The latest transform, not the one at the stamp: the two lenses sit on one
  // rigid body (drivers publish it on /tf_static), and the manager thread must
  // not wait here.
  std::string why;
  const std::optional<Eigen::Matrix4d> T = lookup(rgb_frame, depth_frame, ros::Time(0), 0.0, why);
  if (!T) {
    // depth/camera_info says the depth is a camera of its own: never use it as
    // registered; wait for the driver's (static) transform instead.
    waiting = "depth is in '" + depth_frame + "', colour in '" + rgb_frame +
              "', and tf cannot relate them yet (publish the driver's static transforms): " + why;
    return std::nullopt;
  }
  // Two lenses of one sensor: a depth camera metres away is a wrong transform.
  const double distance = T->topRightCorner<3, 1>().norm();
  if (!(distance <= 1.0)) {
    waiting = "the depth -> colour transform ('" + depth_frame + "' in '" + rgb_frame + "') on tf is " +
              std::to_string(distance) + " m long, not two lenses of one camera: fix the driver's static transforms";
    return std::nullopt;
  }
  camera.T_color_depth = Eigen::Isometry3d(*T);
  return camera;
}

void RegistrationNodelet::onCloud(const sensor_msgs::ImageConstPtr& rgb, const sensor_msgs::CameraInfoConstPtr& info,
                                  const sensor_msgs::PointCloud2ConstPtr& cloud) {
  acceptFrame(rgb->header, cloud->header.stamp.toSec(), cloud->header.frame_id, rgb->header.frame_id,
              [&] { return toRgbdFrame(*rgb, *info, *cloud); });
}

// Runs on the manager's thread: converts and hands over, nothing heavier.
template <typename Convert>
void RegistrationNodelet::acceptFrame(const std_msgs::Header& rgb_header, double depth_stamp,
                                      const std::string& depth_frame, const std::string& points_frame,
                                      Convert&& convert) {
  monitor_.synchronised(rgb_header.stamp.toSec(), depth_stamp);
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++received_;
    last_stamp_offset_ = rgb_header.stamp.toSec() - depth_stamp;
  }
  if (depth_frame != points_frame && !warned_frame_ids_) {
    warned_frame_ids_ = true;
    NODELET_WARN(
        "depth frame '%s' differs from the colour frame '%s', and it is used as if registered to colour: "
        "register depth (realsense align_depth:=true, openni2 depth_registration:=true), or publish "
        "depth/camera_info and the depth -> colour transform on tf; continuing in '%s'",
        depth_frame.c_str(), rgb_header.frame_id.c_str(), points_frame.c_str());
  }
  Pending pending;
  pending.stamp = rgb_header.stamp;
  pending.arrival = ros::WallTime::now();
  // An image without a frame id is taken to be in frame_id (no extrinsic).
  pending.camera_frame = points_frame.empty() ? options_.frame_id : points_frame;
  // A bare camera moves the colour camera's frame, also when the points are in an
  // unregistered depth camera's: that one is the driver's child of the colour frame.
  const std::string& colour_frame = rgb_header.frame_id.empty() ? pending.camera_frame : rgb_header.frame_id;
  pending.frame_id = options_.frame_id.empty() ? colour_frame : options_.frame_id;
  if (pending.frame_id.empty()) {
    NODELET_WARN_ONCE("frames have an empty frame_id and the frame_id parameter is empty: they are refused");
    publishFailure(rgb_header.stamp,
                   "rgb/image.header.frame_id is empty: set the driver's frame id or the node's frame_id parameter",
                   true);
    return;
  }
  // tf2 would refuse such names or, worse, publish them.
  const auto bad_frame_name = [&](const std::string& field, const std::string& frame) {
    const std::string why = frame.empty() ? std::string() : frameIdProblem(frame);
    if (why.empty()) return false;
    NODELET_WARN_THROTTLE(5.0, "rejected frame: %s: %s", field.c_str(), why.c_str());
    publishFailure(rgb_header.stamp, field + ": " + why, true);
    return true;
  };
  if (bad_frame_name("rgb/image.header.frame_id", rgb_header.frame_id) ||
      bad_frame_name(input_topics_.back() + ".header.frame_id", depth_frame))
    return;
  // The previous stamp comes from the same locked check: two manager threads may
  // hand over frames at once.
  double last_stamp = -1.0;
  const StampPolicy::Verdict verdict = stamps_.check(rgb_header.stamp.toSec(), ros::Time::now().toSec(), &last_stamp);
  if (verdict == StampPolicy::Verdict::Restart) {
    NODELET_WARN("%s", StampPolicy::explain(verdict, rgb_header.stamp.toSec(), last_stamp).c_str());
    std::lock_guard<std::mutex> lock(tracker_mutex_);
    odometry_->reset();  // keyframes stay: ~register still reaches them
    motion_guess_.forget();
    if (loops_) loops_->keepMapAndRestart();  // the new odometry is localised in the map so far
    std::lock_guard<std::mutex> stats(stats_mutex_);
    ++restarts_;
  } else if (verdict != StampPolicy::Verdict::Accept) {
    const std::string why = StampPolicy::explain(verdict, rgb_header.stamp.toSec(), last_stamp);
    NODELET_WARN_THROTTLE(10.0, "%s", why.c_str());
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++refused_stamps_;
    }
    publishFailure(rgb_header.stamp, why, true);
    return;
  }
  try {
    pending.frame = std::make_shared<const cmhanet::RgbdFrame>(convert());
  } catch (const std::exception& e) {  // InputError; anything else must not reach the manager either
    NODELET_WARN_THROTTLE(5.0, "rejected frame: %s", e.what());
    publishFailure(rgb_header.stamp, e.what(), true);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    depth_registered_ = pending.frame->depth_registered_to_color;
  }
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    if (pending_) {
      std::lock_guard<std::mutex> stats(stats_mutex_);
      ++dropped_;  // newest-frame policy: the worker had not reached this one yet
    }
    pending_ = pending;
    latest_frame_ = pending.frame;
  }
  pending_cv_.notify_one();
}
void RegistrationNodelet::subscribeInputs(ros::NodeHandle& nh) {
  if (options_.subscribe_cloud)
    subscribe<Cloud>(nh, cloud_in_);
  else
    subscribe<Image>(nh, depth_in_);
}

}  // namespace cmhanet_ros
