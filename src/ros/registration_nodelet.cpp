#include "cmhanet_ros/registration_nodelet.hpp"

#include <nav_msgs/Odometry.h>
#include <visualization_msgs/MarkerArray.h>

#include <pluginlib/class_list_macros.hpp>

#include "cmhanet_ros/RegistrationStatus.h"

// The nodelet's wiring: parameters, the registrar, publishers, threads and
// services. Each job has a file of its own: nodelet_inputs.cpp (subscriptions
// and synchronisation), nodelet_tracking.cpp (the worker), nodelet_global.cpp
// (keyframe checks, relocalisation), nodelet_services.cpp, nodelet_status.cpp
// (status, watchdog, diagnostics).

namespace cmhanet_ros {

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
  // The map's keyframes keep their frames, so that ~save_map can write them.
  options_.keyframes.keep_sources = options_.loops.enabled;
  keyframe_registration_ = std::make_unique<KeyframeRegistration>(*registrar_, *store_, options_.keyframes);
  if (options_.loops.enabled) {
    options_.loops.step_noise = options_.odometry.step_noise;
    loops_ = std::make_unique<LoopClosure>(*registrar_, *store_, options_.loops);
    map_path_pub_ = pnh.advertise<nav_msgs::Path>("map_path", 1, true);                            // latched
    loop_markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("loop_closures", 1, true);  // latched
  }
  if (!options_.map_file.empty()) {
    std::string message;
    uint32_t keyframes = 0;
    if (loadMapFile(options_.map_file, message, keyframes))
      NODELET_INFO("%s", message.c_str());
    else
      NODELET_ERROR("%s", message.c_str());
  }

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

  subscribeInputs(nh);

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
  save_map_srv_ = request_nh.advertiseService("save_map", &RegistrationNodelet::saveMapService, this);
  load_map_srv_ = request_nh.advertiseService("load_map", &RegistrationNodelet::loadMapService, this);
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

}  // namespace cmhanet_ros

PLUGINLIB_EXPORT_CLASS(cmhanet_ros::RegistrationNodelet, nodelet::Nodelet)
