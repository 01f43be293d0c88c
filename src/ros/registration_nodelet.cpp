#include "cmhanet_ros/registration_nodelet.hpp"

#include <geometry_msgs/TransformStamped.h>
#include <malloc.h>
#include <nav_msgs/Odometry.h>
#include <sys/resource.h>
#include <tf2_eigen/tf2_eigen.h>
#include <unistd.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <boost/bind/bind.hpp>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <pluginlib/class_list_macros.hpp>

#include "cmhanet/errors.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet_ros/RegistrationStatus.h"
#include "cmhanet_ros/compressed_image.hpp"
#include "cmhanet_ros/frame_conversion.hpp"
#include "cmhanet_ros/ros_output.hpp"

namespace cmhanet_ros {

namespace {

void returnFreedMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

// Keyframe checks that may wait for the global front end (doc/decisions/node-memory.md).
constexpr size_t kMaxWaitingChecks = 8;

// rtabmap's BAD_COVARIANCE: the variance of a quantity nothing is known of.
constexpr double kUnknownVariance = 9999.0;

uint8_t toStatusState(TrackingState state) {
  switch (state) {
    case TrackingState::Initializing:
      return RegistrationStatus::INITIALIZING;
    case TrackingState::Tracking:
      return RegistrationStatus::TRACKING;
    case TrackingState::Lost:
      return RegistrationStatus::LOST;
  }
  return RegistrationStatus::LOST;
}

}  // namespace

RegistrationNodelet::~RegistrationNodelet() {
  // Everything that calls into this object stops before any member goes: the
  // manager's threads (inputs), the timer and service threads, then the worker.
  // Members are destroyed in reverse order of declaration afterwards. Closing the
  // input gate waits for an input callback that is running (unsubscribing does
  // not while ROS shuts down: input_gate.hpp).
  input_gate_.close();
  synchronizer_.reset();
  for (ros::Subscriber* s : {&rgb_sub_, &info_sub_, &depth_sub_, &cloud_sub_, &depth_info_sub_}) s->shutdown();
  watchdog_.stop();
  if (service_spinner_) service_spinner_->stop();
  if (request_spinner_) request_spinner_->stop();
  add_keyframe_srv_.shutdown();
  register_srv_.shutdown();
  reset_srv_.shutdown();
  reset_to_pose_srv_.shutdown();
  pause_srv_.shutdown();
  for (ros::ServiceServer* alias : {&reset_odom_srv_, &reset_odom_to_pose_srv_, &pause_odom_srv_, &resume_odom_srv_})
    alias->shutdown();
  resume_srv_.shutdown();
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    stopping_ = true;
  }
  pending_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  {
    std::lock_guard<std::mutex> lock(global_mutex_);
    global_stopping_ = true;
  }
  global_cv_.notify_all();
  if (check_worker_.joinable()) check_worker_.join();
  if (relocalise_worker_.joinable()) relocalise_worker_.join();
}

void RegistrationNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  ParameterReport report;
  options_ = loadNodeOptions(pnh, &report);
  parameter_problems_ = report.problems;
  unknown_parameters_ = report.unknown;
  for (const auto& problem : report.problems) NODELET_ERROR("parameter %s", problem.c_str());
  for (const auto& name : report.unknown)
    NODELET_WARN("parameter %s is not one of this node's (misspelt?); ignored", pnh.resolveName(name).c_str());
  makeRegistrar();
  store_ = std::make_unique<KeyframeStore>(options_.max_keyframes, [registrar = registrar_.get()](const auto& frame) {
    return registrar->forStorage(frame);
  });
  odometry_ = std::make_unique<FrameOdometry>(options_.odometry, *store_);
  keyframe_registration_ = std::make_unique<KeyframeRegistration>(*registrar_, *store_, options_.keyframes);

  odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
  status_pub_ = pnh.advertise<RegistrationStatus>("status", 10);
  correspondences_pub_ = pnh.advertise<CorrespondenceArray>("correspondences", 2);
  markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("correspondence_markers", 2, true);  // latched
  cloud_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("aligned_cloud", 2);
  display_ = std::make_unique<DisplayPublisher>(pnh, options_.odom_frame_id);
  tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
  base_odometry_.setInitialPose(options_.initial_pose);

  worker_ = std::thread(&RegistrationNodelet::workerLoop, this);
  check_worker_ = std::thread(&RegistrationNodelet::globalLoop, this, GlobalRequest::Kind::CheckKeyframe);
  relocalise_worker_ = std::thread(&RegistrationNodelet::globalLoop, this, GlobalRequest::Kind::Relocalise);

  if (options_.subscribe_cloud)
    subscribe<Cloud>(nh, cloud_in_);
  else
    subscribe<Image>(nh, depth_in_);

  // Services on a private queue with its own thread (a registration takes
  // hundreds of ms); the watchdog and diagnostics on another, so that a service
  // call never holds them up.
  ros::NodeHandle request_nh(pnh);
  request_nh.setCallbackQueue(&request_queue_);
  add_keyframe_srv_ = request_nh.advertiseService("add_keyframe", &RegistrationNodelet::addKeyframe, this);
  register_srv_ = request_nh.advertiseService("register", &RegistrationNodelet::registerKeyframes, this);
  reset_srv_ = request_nh.advertiseService("reset", &RegistrationNodelet::reset, this);
  reset_to_pose_srv_ = request_nh.advertiseService("reset_to_pose", &RegistrationNodelet::resetToPose, this);
  pause_srv_ = request_nh.advertiseService("pause", &RegistrationNodelet::pause, this);
  resume_srv_ = request_nh.advertiseService("resume", &RegistrationNodelet::resume, this);
  reset_odom_srv_ = request_nh.advertiseService("reset_odom", &RegistrationNodelet::resetOdom, this);
  reset_odom_to_pose_srv_ = request_nh.advertiseService("reset_odom_to_pose", &RegistrationNodelet::resetToPose, this);
  pause_odom_srv_ = request_nh.advertiseService("pause_odom", &RegistrationNodelet::pause, this);
  resume_odom_srv_ = request_nh.advertiseService("resume_odom", &RegistrationNodelet::resume, this);
  request_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &request_queue_);
  request_spinner_->start();
  ros::NodeHandle service_nh(pnh);
  service_nh.setCallbackQueue(&service_queue_);
  // Wall time: it must keep explaining even when a replay's /clock is missing or paused.
  watchdog_ = service_nh.createWallTimer(ros::WallDuration(1.0), &RegistrationNodelet::onWatchdog, this);
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID("cmhanet_ros");
  updater_->add("registration", this, &RegistrationNodelet::diagnose);
  service_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &service_queue_);
  service_spinner_->start();

  NODELET_INFO(
      "cmhanet registration: dense tracker on every frame, global front end %s, estimator %s, %s sync on %s, %s, %s",
      options_.registration.method.c_str(), cmhanet::toString(options_.registration.estimator).c_str(),
      options_.approx_sync ? "approximate" : "exact", nh.resolveName("rgb/image").c_str(),
      nh.resolveName("rgb/camera_info").c_str(),
      nh.resolveName(options_.subscribe_cloud ? "cloud" : "depth/image").c_str());
  NODELET_INFO(
      "cmhanet registration: tf %s -> %s%s; transports rgb %s, depth %s; depth registered to colour unless "
      "%s and the depth -> colour transform come; model %s",
      options_.odom_frame_id.c_str(),
      options_.frame_id.empty() ? "the colour image's frame" : options_.frame_id.c_str(),
      options_.publish_tf ? "" : " (not published)", options_.rgb_transport.c_str(),
      options_.subscribe_cloud ? "cloud" : options_.depth_transport.c_str(),
      nh.resolveName("depth/camera_info").c_str(), options_.model.empty() ? "none" : options_.model.c_str());
}

void RegistrationNodelet::makeRegistrar() {
  try {
    registrar_ = std::make_unique<cmhanet::Registrar>(options_.registration);
    return;
  } catch (const std::exception& e) {  // model::ModelError, InputError: a model that cannot be used
    if (options_.registration.method == "classical") {
      // Options the registrar refuses that loadNodeOptions let through.
      parameter_problems_.push_back(e.what());
      NODELET_ERROR("registration parameters refused: %s; using the registrar's defaults", e.what());
      cmhanet::RegistrationOptions defaults;
      defaults.rotated_looks_deg = 0.0;
      options_.registration = defaults;
      registrar_ = std::make_unique<cmhanet::Registrar>(options_.registration);
      return;
    }
    model_problem_ = e.what();
    NODELET_ERROR("cannot use the CMHANet model: %s; falling back to the classical front end", e.what());
  }
  options_.registration.method = "classical";
  options_.registration.estimator = cmhanet::Estimator::Ransac;
  makeRegistrar();
}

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

void RegistrationNodelet::workerLoop() {
  while (true) {
    Pending pending;
    {
      std::unique_lock<std::mutex> lock(pending_mutex_);
      pending_cv_.wait(lock, [this] { return stopping_ || pending_.has_value(); });
      if (stopping_) return;
      pending = std::move(*pending_);
      pending_.reset();
    }
    if (!paused_) process(pending);
  }
}

std::optional<Eigen::Matrix4d> RegistrationNodelet::lookup(const std::string& parent, const std::string& child,
                                                           const ros::Time& stamp, double wait,
                                                           std::string& why) const {
  try {
    return tf2::transformToEigen(tf_buffer_->lookupTransform(parent, child, stamp, ros::Duration(wait))).matrix();
  } catch (const tf2::TransformException& e) {
    why = e.what();
    return std::nullopt;
  }
}

std::optional<Eigen::Matrix4d> RegistrationNodelet::baseFromCamera(const Pending& pending) {
  if (pending.frame_id == pending.camera_frame) return Eigen::Matrix4d::Identity();
  std::string reason;
  const std::optional<Eigen::Matrix4d> T =
      lookup(pending.frame_id, pending.camera_frame, pending.stamp, options_.wait_for_transform_duration, reason);
  if (T) return T;
  const std::string why = "cannot place the camera '" + pending.camera_frame + "' on frame_id '" + pending.frame_id +
                          "' (" + reason +
                          "): publish that transform on tf (robot_state_publisher, static_transform_publisher) "
                          "or set frame_id to the camera's frame, or to \"\" for a bare camera";
  NODELET_WARN_THROTTLE(5.0, "%s", why.c_str());
  publishFailure(pending.stamp, why, false);
  return std::nullopt;
}

std::optional<Eigen::Matrix4d> RegistrationNodelet::guessedBase(const Pending& pending) {
  if (options_.guess_frame_id.empty()) return std::nullopt;
  std::string why;
  const std::optional<Eigen::Matrix4d> T =
      lookup(options_.guess_frame_id, pending.frame_id, pending.stamp, options_.wait_for_transform_duration, why);
  if (!T)
    NODELET_WARN_THROTTLE(5.0,
                          "no guess for this frame: %s; tracked from constant velocity, and no tf published "
                          "(odom -> %s needs the guess at the frame's stamp)",
                          why.c_str(), options_.guess_frame_id.c_str());
  return T;
}

size_t RegistrationNodelet::dropChecksBehind() {
  // Each waiting check holds its frame and depth pyramid (a few MB): when the
  // global front end cannot keep up (a loaded computer, a bag played fast), the
  // oldest checks give way, as the newest frame does for the tracker. Requests of
  // an earlier odometry generation would be skipped when served; they go now.
  const uint64_t generation = odometry_->generation();
  for (auto it = global_queue_.begin(); it != global_queue_.end();)
    it = it->generation != generation ? global_queue_.erase(it) : std::next(it);
  size_t dropped = 0;
  size_t waiting = std::count_if(global_queue_.begin(), global_queue_.end(),
                                 [](const GlobalRequest& r) { return r.kind == GlobalRequest::Kind::CheckKeyframe; });
  for (auto it = global_queue_.begin(); waiting > kMaxWaitingChecks && it != global_queue_.end();)
    if (it->kind == GlobalRequest::Kind::CheckKeyframe) {
      it = global_queue_.erase(it);
      --waiting;
      ++dropped;
    } else {
      ++it;
    }
  return dropped;
}

std::string RegistrationNodelet::reparentingProblem(const std::string& child) {
  // Decided once per frame: after the node publishes odom -> child, tf shows odom
  // as its parent whatever the driver had published.
  const auto known = tf_children_.find(child);
  if (known != tf_children_.end()) return known->second;
  std::string parent, why;
  if (tf_buffer_->_getParent(child, ros::Time(0), parent) && !parent.empty() && parent != options_.odom_frame_id)
    why = "frame_id '" + child + "' already has the parent '" + parent + "' on tf; publishing " +
          options_.odom_frame_id + " -> " + child +
          " would take that frame over and break its tree: set frame_id to the root of the camera's tree (the "
          "driver's camera_link) or of the robot's (base_link), or publish_tf false";
  tf_children_[child] = why;
  if (!why.empty()) NODELET_ERROR("%s", why.c_str());
  return why;
}

void RegistrationNodelet::process(const Pending& pending) {
  try {
    if (options_.publish_tf) {
      const std::string why =
          reparentingProblem(options_.guess_frame_id.empty() ? pending.frame_id : options_.guess_frame_id);
      if (!why.empty()) {
        publishFailure(pending.stamp, why, false);
        return;
      }
    }
    const std::optional<Eigen::Matrix4d> T_base_camera = baseFromCamera(pending);
    if (!T_base_camera) return;
    const std::optional<Eigen::Matrix4d> T_guess_base = guessedBase(pending);
    OdometryUpdate update;
    BasePose base;
    {
      std::lock_guard<std::mutex> lock(tracker_mutex_);
      std::optional<Eigen::Matrix4d> motion_prior;
      if (T_guess_base)
        motion_prior = motion_guess_.cameraMotion(*T_guess_base, *T_base_camera);
      else
        motion_guess_.forget();
      update = odometry_->track(pending.frame, pending.stamp.toSec(), pending.frame_id, motion_prior);
      base = base_odometry_.toBase(update, *T_base_camera);
    }
    if (update.request) {
      size_t skipped = 0;
      {
        std::lock_guard<std::mutex> lock(global_mutex_);
        // A relocalisation goes first: no pose is published until it is answered,
        // while a keyframe check only confirms poses already out.
        if (update.request->kind == GlobalRequest::Kind::Relocalise) {
          global_queue_.push_front(std::move(*update.request));
        } else {
          global_queue_.push_back(std::move(*update.request));
          skipped = dropChecksBehind();
        }
      }
      if (skipped > 0) {
        NODELET_WARN_THROTTLE(10.0,
                              "the global front end is behind the keyframes: %zu keyframe checks skipped (the "
                              "oldest waiting ones; their keyframes are not stored)",
                              skipped);
        std::lock_guard<std::mutex> lock(stats_mutex_);
        checks_skipped_ += static_cast<uint32_t>(skipped);
      }
      global_cv_.notify_all();  // two threads wait, each for its own kind
    }
    publishUpdate(pending, update, base, T_guess_base);
  } catch (const cmhanet::InputError& e) {
    NODELET_WARN_THROTTLE(5.0, "rejected frame: %s", e.what());
    publishFailure(pending.stamp, e.what(), true);
  } catch (const std::exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "tracking failed: %s", e.what());
    publishFailure(pending.stamp, std::string("internal error: ") + e.what(), false);
  }
}

void RegistrationNodelet::publishUpdate(const Pending& pending, const OdometryUpdate& update, const BasePose& base,
                                        const std::optional<Eigen::Matrix4d>& T_guess_base) {
  const cmhanet::DenseTrackResult& r = update.dense;
  if (!update.success && options_.publish_null_when_lost) {
    // rtabmap's "no pose": a zero pose with a valid quaternion and BAD_COVARIANCE
    // (9999) on every diagonal, so that a filter gives it no weight.
    nav_msgs::Odometry null;
    null.header.stamp = pending.stamp;
    null.header.frame_id = options_.odom_frame_id;
    null.child_frame_id = pending.frame_id;
    null.pose.pose.orientation.w = 1.0;
    for (int k = 0; k < 6; ++k) null.pose.covariance[k * 7] = null.twist.covariance[k * 7] = kUnknownVariance;
    odom_pub_.publish(null);
  }
  if (update.success) {
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = pending.stamp;
    tf.header.frame_id = options_.odom_frame_id;
    tf.child_frame_id = pending.frame_id;
    tf.transform = toTransformMsg(base.T_odom_base);
    nav_msgs::Odometry odom;
    odom.header = tf.header;
    odom.child_frame_id = pending.frame_id;
    odom.pose.pose.position.x = tf.transform.translation.x;
    odom.pose.pose.position.y = tf.transform.translation.y;
    odom.pose.pose.position.z = tf.transform.translation.z;
    odom.pose.pose.orientation = tf.transform.rotation;
    // With a guess frame the base already has a parent (the guess): tf gets the
    // correction odom -> guess, and nothing when this frame's guess is missing.
    if (!options_.guess_frame_id.empty() && T_guess_base) {
      tf.child_frame_id = options_.guess_frame_id;
      tf.transform = toTransformMsg(MotionGuess::correction(base.T_odom_base, *T_guess_base));
    }
    if (options_.publish_tf && (options_.guess_frame_id.empty() || T_guess_base)) tf_broadcaster_->sendTransform(tf);

    for (int k = 0; k < 36; ++k) odom.pose.covariance[k] = base.covariance(k / 6, k % 6);
    if (base.twist) {
      const auto& v = *base.twist;
      odom.twist.twist.linear.x = v(0), odom.twist.twist.linear.y = v(1), odom.twist.twist.linear.z = v(2);
      odom.twist.twist.angular.x = v(3), odom.twist.twist.angular.y = v(4), odom.twist.twist.angular.z = v(5);
      for (int k = 0; k < 36; ++k) odom.twist.covariance[k] = base.twist_covariance(k / 6, k % 6);
    } else {
      // First frame after a start or a loss: no motion known yet (rtabmap's BAD_COVARIANCE).
      for (int k = 0; k < 6; ++k) odom.twist.covariance[k * 7] = kUnknownVariance;
    }
    odom_pub_.publish(odom);
    if (update.origin) display_->reset();  // a start, ~reset or a restarted clock: a new trajectory
    display_->addPose(pending.stamp, base.T_odom_base);
  }
  TrackingState previous;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);  // ~reset writes it from the service thread
    previous = last_state_;
  }
  if (!update.success && previous != TrackingState::Lost) NODELET_WARN("tracking LOST: %s", update.message.c_str());
  if (update.recovered) NODELET_INFO("tracking recovered against keyframe %d", update.keyframe_id);

  RegistrationStatus status;
  status.header.stamp = pending.stamp;
  status.header.frame_id = pending.frame_id;
  status.success = update.success;
  status.state = toStatusState(update.state);
  status.message = update.message;
  status.front_end = "dense_tracker";
  status.inliers = r.inliers;
  status.inlier_ratio = static_cast<float>(r.inlier_fraction);
  status.overlap = static_cast<float>(r.inlier_fraction);
  status.stage_names = {"pyramid", "dense_track"};
  status.stage_seconds = {static_cast<float>(update.pyramid_seconds), static_cast<float>(update.track_seconds)};
  status.keyframe_id = static_cast<uint32_t>(std::max(update.keyframe_id, 0));
  status.latency_seconds = static_cast<float>((ros::Time::now() - pending.stamp).toSec());
  const double wall_latency = (ros::WallTime::now() - pending.arrival).toSec();
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++processed_;
    if (!update.success) ++lost_;
    last_keyframe_id_ = std::max(update.keyframe_id, 0);
    last_state_ = update.state;
    last_latency_ = status.latency_seconds;
    last_wall_latency_ = wall_latency;
    last_tracker_seconds_ = update.pyramid_seconds + update.track_seconds;
    last_problem_ = update.success ? "" : update.message;
    fillCounters(status);
  }
  status_pub_.publish(status);
  if (update.success && cloud_pub_.getNumSubscribers() > 0 && update.pyramid && update.pyramid->size() > 1)
    cloud_pub_.publish(toCloudMsg(cmhanet::vertexCloud((*update.pyramid)[1]), base.T_odom_camera,
                                  options_.odom_frame_id, pending.stamp));
}

void RegistrationNodelet::globalLoop(GlobalRequest::Kind kind) {
  // Raising one's own nice value needs no privilege; per thread on Linux.
  if (kind == GlobalRequest::Kind::CheckKeyframe && options_.keyframe_check_nice != 0 &&
      setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), options_.keyframe_check_nice) != 0)
    NODELET_WARN("keyframe_check_nice %d not applied: %s", options_.keyframe_check_nice, std::strerror(errno));
  const auto first_of_kind = [this, kind] {
    return std::find_if(global_queue_.begin(), global_queue_.end(),
                        [kind](const GlobalRequest& r) { return r.kind == kind; });
  };
  // The newest keyframe prepared ahead of its check (generation, id): once each.
  std::pair<uint64_t, int> prepared_ahead{0, -1};
  while (true) {
    GlobalRequest request;
    std::optional<GlobalRequest> ahead;
    {
      std::unique_lock<std::mutex> lock(global_mutex_);
      // Checks also wait while a relocalisation is out: it has the cores to itself
      // (with a check in progress finishing at its lower priority).
      global_cv_.wait(lock, [&] {
        return global_stopping_ || (first_of_kind() != global_queue_.end() &&
                                    (kind == GlobalRequest::Kind::Relocalise || !relocalisation_running_));
      });
      if (global_stopping_) return;
      const auto next = first_of_kind();
      // Checks behind: the newest keyframe is prepared first (its check keeps the
      // preparation), so that a loss now is relocalised against it without
      // encoding it then. The checks themselves stay in order.
      const auto newest = std::find_if(global_queue_.rbegin(), global_queue_.rend(), [](const GlobalRequest& r) {
        return r.kind == GlobalRequest::Kind::CheckKeyframe;
      });
      if (kind == GlobalRequest::Kind::CheckKeyframe && newest != global_queue_.rend() && &*newest != &*next &&
          std::make_pair(newest->generation, newest->keyframe_id) != prepared_ahead) {
        ahead = *newest;
        prepared_ahead = {newest->generation, newest->keyframe_id};
      } else {
        request = std::move(*next);
        global_queue_.erase(next);
        if (kind == GlobalRequest::Kind::Relocalise)
          relocalisation_running_ = true;
        else
          checking_ = request;
      }
    }
    if (ahead) {
      try {
        if (ahead->generation == odometry_->generation()) keyframe_registration_->prepareAhead(*ahead);
      } catch (const std::exception& e) {  // its check meets it again and reports it
        NODELET_ERROR_THROTTLE(5.0, "keyframe %d could not be prepared ahead of its check: %s", ahead->keyframe_id,
                               e.what());
      }
      continue;
    }
    if (request.generation == odometry_->generation()) serve(request);  // else asked before a reset
    {
      std::lock_guard<std::mutex> lock(global_mutex_);
      if (kind == GlobalRequest::Kind::Relocalise)
        relocalisation_running_ = false;
      else
        checking_.reset();
    }
    if (kind == GlobalRequest::Kind::Relocalise) global_cv_.notify_all();
  }
}

void RegistrationNodelet::serve(const GlobalRequest& request) {
  try {
    if (request.kind == GlobalRequest::Kind::CheckKeyframe) {
      const KeyframeCheck check = keyframe_registration_->check(request);
      if (check.disagrees && options_.keyframes.correct)
        odometry_->correctKeyframe(request.generation, check.keyframe_id, check.T_previous_tracked,
                                   check.T_previous_keyframe);
      publishCheck(request, check);
    } else {
      // The tracker's newest keyframe may not be stored yet, its check in progress
      // or waiting (behind on a loaded machine): the relocalisation tries it first.
      std::optional<GlobalRequest> unchecked;
      {
        std::lock_guard<std::mutex> lock(global_mutex_);
        const auto consider = [&](const GlobalRequest& check) {
          if (check.kind == GlobalRequest::Kind::CheckKeyframe && check.generation == request.generation &&
              (!unchecked || check.keyframe_id > unchecked->keyframe_id))
            unchecked = check;
        };
        if (checking_) consider(*checking_);
        for (const GlobalRequest& waiting : global_queue_) consider(waiting);
      }
      const RelocalisationAttempt attempt =
          keyframe_registration_->relocalise(request, unchecked ? &*unchecked : nullptr);
      std::optional<FrameOdometry::Relocalisation> found;
      if (attempt.success)
        found = FrameOdometry::Relocalisation{attempt.keyframe_id, attempt.T_odom_frame, attempt.result.covariance,
                                              request.pyramid};
      odometry_->relocalised(request.generation, found);
      publishRelocalisation(request, attempt);
    }
  } catch (const std::exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "global registration failed: %s", e.what());
    if (request.kind == GlobalRequest::Kind::Relocalise) odometry_->relocalised(request.generation, std::nullopt);
  }
}

void RegistrationNodelet::publishCheck(const GlobalRequest& request, const KeyframeCheck& check) {
  const ros::Time stamp(request.stamp);
  Eigen::Matrix4d T_odom_first_camera;
  {
    std::lock_guard<std::mutex> lock(tracker_mutex_);
    T_odom_first_camera = base_odometry_.odomFromFirstCamera();
  }
  if (request.frame) display_->publishKeyframe(*request.frame, T_odom_first_camera * check.T_odom_keyframe, stamp);
  if (check.previous_id < 0) return;  // the first keyframe: nothing to check against
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++checks_;
    if (!check.registered) ++unverified_;
    if (check.disagrees) ++disagreements_;
    if (check.tracked_supported) ++disagreements_kept_;
  }
  if (check.disagrees)
    NODELET_WARN(
        "keyframe %d: the global front end (%s) disagrees with the tracked step from keyframe %d by "
        "%.3f m / %.1f deg; %s",
        check.keyframe_id, check.result.front_end.c_str(), check.previous_id, check.disagreement_m,
        check.disagreement_deg,
        check.tracked_supported      ? "kept the tracked step: the frames support it as well"
        : options_.keyframes.correct ? "corrected"
                                     : "kept the tracked step (keyframe_check_correct: false)");
  else
    NODELET_DEBUG("keyframe %d: %s", check.keyframe_id, check.message.c_str());
  const cmhanet::RegistrationResult& r = check.result;
  if (r.correspondences.empty()) return;
  std_msgs::Header header;
  header.stamp = stamp;
  header.frame_id = "keyframe_" + std::to_string(check.previous_id);
  if (correspondences_pub_.getNumSubscribers() > 0)
    correspondences_pub_.publish(toCorrespondenceArray(r, header, "keyframe_" + std::to_string(check.keyframe_id)));
  if (check.registered) {  // latched, built whether or not RViz listens yet
    const Eigen::Vector3d offset(options_.marker_target_offset[0], options_.marker_target_offset[1],
                                 options_.marker_target_offset[2]);
    markers_pub_.publish(toCorrespondenceMarkers(r, T_odom_first_camera * check.T_odom_keyframe,
                                                 T_odom_first_camera * check.T_odom_previous, options_.odom_frame_id,
                                                 stamp, offset));
  }
}

void RegistrationNodelet::publishRelocalisation(const GlobalRequest& request, const RelocalisationAttempt& attempt) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++relocalisation_attempts_;
    if (attempt.success) ++relocalisations_;
  }
  std::string stages;
  for (const auto& t : attempt.timings)
    if (t.seconds >= 0.01) stages += " " + t.stage + " " + std::to_string(static_cast<int>(1000 * t.seconds));
  if (attempt.success)
    NODELET_INFO(
        "relocalised the frame at %.3f against keyframe %d (at %.3f; %s, %d tried, %d frames prepared) in %.2f s "
        "(ms:%s)",
        request.stamp, attempt.matched_id, attempt.matched_stamp, attempt.result.front_end.c_str(), attempt.tried,
        attempt.prepared_now, attempt.seconds(), stages.c_str());
  else
    NODELET_WARN_THROTTLE(2.0, "relocalisation failed in %.2f s (ms:%s): %s", attempt.seconds(), stages.c_str(),
                          attempt.message.c_str());
}

void RegistrationNodelet::fillCounters(RegistrationStatus& status) const {
  status.frames_received = received_;
  status.frames_processed = processed_;
  status.frames_dropped = dropped_;
  status.frames_rejected = rejected_;
  status.frames_lost = lost_;
  status.keyframe_checks = checks_;
  status.keyframe_disagreements = disagreements_;
  status.keyframe_disagreements_kept = disagreements_kept_;
  status.relocalisations = relocalisations_;
}

void RegistrationNodelet::publishFailure(const ros::Time& stamp, const std::string& message, bool rejected) {
  RegistrationStatus status;
  status.header.stamp = stamp;
  status.success = false;
  status.front_end = options_.registration.method;
  status.message = message;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (rejected) ++rejected_;
    last_problem_ = message;
    status.state = toStatusState(last_state_);
    fillCounters(status);
    // Not tracker_->currentKeyframeId(): the worker writes it while this runs on
    // the manager's and the watchdog's threads.
    status.keyframe_id = static_cast<uint32_t>(last_keyframe_id_);
  }
  status_pub_.publish(status);
}

bool RegistrationNodelet::addKeyframe(AddKeyframe::Request&, AddKeyframe::Response& res) {
  std::shared_ptr<const cmhanet::RgbdFrame> frame;
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    frame = latest_frame_;
  }
  if (!frame) {
    res.success = false;
    res.message = "no synchronised frame received yet (see ~status and the diagnostics for why)";
    return true;
  }
  try {
    Keyframe keyframe;
    keyframe.stamp = frame->stamp;
    keyframe.frame_id = frame->frame_id;
    keyframe.frame = std::make_shared<const cmhanet::PreparedFrame>(registrar_->prepare(*frame));
    res.id = static_cast<uint32_t>(store_->add(keyframe));
    res.stamp = ros::Time(frame->stamp);
    res.frame_id = frame->frame_id;
    res.success = true;
    res.message = "stored keyframe " + std::to_string(res.id) + " (" + std::to_string(store_->size()) + " in store)";
  } catch (const std::exception& e) {  // InputError, or the front end's own failure
    res.success = false;
    res.message = std::string("latest frame cannot be a keyframe: ") + e.what();
  }
  return true;
}

bool RegistrationNodelet::registerKeyframes(Register::Request& req, Register::Response& res) {
  const auto source = store_->get(static_cast<int>(req.source_id));
  const auto target = store_->get(static_cast<int>(req.target_id));
  res.success = false;
  if (!source || !target) {
    res.message = "unknown keyframe id " + std::to_string(!source ? req.source_id : req.target_id) + " (" +
                  std::to_string(store_->size()) + " keyframes in store; ids come from ~add_keyframe or ~status)";
    return true;
  }
  if (!req.method.empty() && req.method != options_.registration.method) {
    res.message =
        "method '" + req.method + "' is not available in this node (front end: " + options_.registration.method + ")";
    return true;
  }
  if (req.use_initial_guess) {
    const auto& t = req.initial_guess.translation;
    const auto& q = req.initial_guess.rotation;
    const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z) || !std::isfinite(norm)) {
      res.message = "initial_guess holds a NaN or infinite value";
      return true;
    }
    if (std::abs(norm - 1.0) > 1e-3) {
      res.message = "initial_guess.rotation is not a unit quaternion (norm " + std::to_string(norm) + ")";
      return true;
    }
  }
  const Eigen::Matrix4d guess = fromTransformMsg(req.initial_guess);
  cmhanet::RegistrationResult r;
  try {
    r = registrar_->align(*source->frame, *target->frame, req.use_initial_guess ? &guess : nullptr,
                          options_.registration.cross_check || options_.register_cross_check);
  } catch (const std::exception& e) {
    res.message = std::string("registration failed: ") + e.what();
    return true;
  }
  res.success = r.success;
  res.message = r.message;
  res.transform = toTransformMsg(r.T_target_source);
  for (int k = 0; k < 36; ++k) res.covariance[k] = r.covariance(k / 6, k % 6);
  res.inliers = r.inliers;
  res.inlier_ratio = static_cast<float>(r.inlier_ratio);
  res.overlap = static_cast<float>(r.overlap);
  fillTimings(r.timings, res.stage_names, res.stage_seconds);
  std_msgs::Header header;
  header.stamp = ros::Time(target->stamp);
  header.frame_id = "keyframe_" + std::to_string(target->id);
  res.correspondences = toCorrespondenceArray(r, header, "keyframe_" + std::to_string(source->id));
  return true;
}

void RegistrationNodelet::resetOdometry(const std::optional<Eigen::Matrix4d>& initial_pose) {
  {
    std::lock_guard<std::mutex> lock(tracker_mutex_);
    odometry_->reset();
    motion_guess_.forget();
    store_->clear();
    if (initial_pose) base_odometry_.setInitialPose(*initial_pose);
  }
  {
    std::lock_guard<std::mutex> lock(global_mutex_);
    global_queue_.clear();
  }
  stamps_.reset();
  std::lock_guard<std::mutex> lock(stats_mutex_);
  last_state_ = TrackingState::Initializing;
  last_keyframe_id_ = 0;
}

bool RegistrationNodelet::reset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  resetOdometry(options_.initial_pose);
  res.success = true;
  res.message =
      "keyframes cleared; the next frame is the new odometry origin, with " + options_.frame_id + " at initial_pose";
  return true;
}

bool RegistrationNodelet::resetOdom(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  resetOdometry(options_.initial_pose);
  NODELET_INFO("reset_odom: keyframes cleared; the next frame is the new odometry origin");
  return true;
}

bool RegistrationNodelet::resetToPose(ResetPose::Request& req, ResetPose::Response& res) {
  if (const std::string why = poseProblem(req.x, req.y, req.z, req.roll, req.pitch, req.yaw); !why.empty()) {
    res.success = false;
    res.message = "pose refused, odometry unchanged: " + why;
    return true;
  }
  resetOdometry(poseFromXyzRpy(req.x, req.y, req.z, req.roll, req.pitch, req.yaw));
  res.success = true;
  res.message = "keyframes cleared; the next frame is the new origin, with " + options_.frame_id + " at the given pose";
  return true;
}

bool RegistrationNodelet::pause(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  paused_ = true;
  NODELET_INFO("paused: frames are not tracked until ~resume");
  return true;
}

bool RegistrationNodelet::resume(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  paused_ = false;
  NODELET_INFO("resumed");
  return true;
}

void RegistrationNodelet::onWatchdog(const ros::WallTimerEvent& event) {
  const double dt = event.last_real.isZero() ? 1.0 : std::max(1e-3, (event.current_real - event.last_real).toSec());
  const InputMonitor::Window window = monitor_.takeWindow();
  std::string explanation;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    input_rates_.clear();
    for (const auto& topic : input_topics_)
      input_rates_[topic] = window.counts.count(topic) ? window.counts.at(topic) / dt : 0.0;
    silent_seconds_ = window.synchronised > 0 ? 0.0 : silent_seconds_ + dt;
    if (silent_seconds_ >= options_.warn_period) {
      explanation =
          InputMonitor::explainNoSync(window, input_topics_, options_.approx_sync, options_.approx_sync_max_interval);
      last_problem_ = explanation;
      silent_seconds_ = 0.0;
    }
  }
  if (!explanation.empty()) {
    NODELET_WARN("%s", explanation.c_str());
    publishFailure(ros::Time::now(), explanation, false);
  }
  // The model keeps freed memory in the heap for the encoder's speed; what the
  // last seconds freed (evicted keyframes, a relocalisation's working set) goes
  // back to the system every five seconds, so that the heap holds one encode's
  // working set, not the largest of every arena since the start.
  if (registrar_->network() && ++trim_countdown_ % 5 == 0) returnFreedMemory();
  // force_update: update() paces itself by ros::Time, which stands still on sim
  // time when a replay's /clock stops or never starts, exactly when the node has
  // something to say. The watchdog's wall-clock second paces it instead.
  updater_->force_update();
}

void RegistrationNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  size_t checks_waiting = 0, relocalisations_waiting = 0;
  {
    std::lock_guard<std::mutex> lock(global_mutex_);
    for (const GlobalRequest& r : global_queue_)
      ++(r.kind == GlobalRequest::Kind::CheckKeyframe ? checks_waiting : relocalisations_waiting);
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  status.add("keyframe checks waiting", checks_waiting);
  status.add("keyframe checks skipped (the global front end was behind)", checks_skipped_);
  status.add("relocalisations waiting", relocalisations_waiting);
  if (!last_problem_.empty())
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, last_problem_);
  else
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, toString(last_state_));
  for (const auto& [topic, rate] : input_rates_) status.add(topic + " rate (Hz)", rate);
  status.add("rgb - depth stamp offset (s)", last_stamp_offset_);
  status.add("latency, stamp to tf (s)", last_latency_);
  status.add("latency, arrival to tf, wall clock (s)", last_wall_latency_);
  status.add("odom frame", options_.odom_frame_id);
  status.add("moving frame", options_.frame_id.empty() ? std::string("the colour image's") : options_.frame_id);
  status.add("rgb transport", options_.rgb_transport);
  status.add("depth transport", options_.subscribe_cloud ? std::string("cloud") : options_.depth_transport);
  status.add("depth path", !depth_registered_   ? std::string("none yet")
                           : *depth_registered_ ? std::string("registered to colour")
                                                : std::string("unregistered: depth/camera_info and the depth -> "
                                                              "colour extrinsic from tf"));
  status.add("parameters refused", parameter_problems_.size());
  for (size_t k = 0; k < parameter_problems_.size(); ++k)
    status.add("parameter problem " + std::to_string(k + 1), parameter_problems_[k]);
  std::string unknown;
  for (const auto& name : unknown_parameters_) unknown += (unknown.empty() ? "" : ", ") + name;
  status.add("parameters not this node's (ignored)", unknown.empty() ? std::string("none") : unknown);
  status.add("frames received", received_);
  status.add("frames processed", processed_);
  status.add("frames dropped (newest-frame policy)", dropped_);
  status.add("frames lost (tracker failed)", lost_);
  status.add("tracker time, last frame (s)", last_tracker_seconds_);
  status.add("keyframe checks by the global front end", checks_);
  status.add("of them disagreeing with the tracker", disagreements_);
  status.add("of those kept: the frames support the tracked step too", disagreements_kept_);
  status.add("of them not verified (global registration failed)", unverified_);
  status.add("relocalisations (succeeded / tried)",
             std::to_string(relocalisations_) + " / " + std::to_string(relocalisation_attempts_));
  status.add("frames rejected (bad input)", rejected_);
  status.add("of them for their stamp (0, repeated or older)", refused_stamps_);
  status.add("restarts (clock jumped back)", restarts_);
  status.add("front end", options_.registration.method);
  status.add("model file", options_.model.empty() ? std::string("none") : options_.model);
  if (const auto* network = registrar_->network()) {
    status.add("model hash (FNV-1a 64)", network->hash());
    status.add("model training step", network->config().training_step);
  }
  if (!model_problem_.empty()) status.add("model problem", model_problem_);
  status.add("keyframes", store_->size());
}

}  // namespace cmhanet_ros

PLUGINLIB_EXPORT_CLASS(cmhanet_ros::RegistrationNodelet, nodelet::Nodelet)
