#pragma once
// The ROS face of the package: synchronised RGB-D in; tf, odometry, status,
// correspondences and clouds out; keyframe services. Three threads of its own:
// the worker tracks every frame it reaches with the frame-rate odometry (newest
// frame only); the global thread runs the network or FPFH front end on
// keyframes and relocalisations, never holding up the worker; services and
// timers run on private callback queues, so the manager's threads are never blocked.
#include <cmhanet_ros/AddKeyframe.h>
#include <cmhanet_ros/MapFile.h>
#include <cmhanet_ros/Register.h>
#include <cmhanet_ros/RegistrationStatus.h>
#include <cmhanet_ros/ResetPose.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <message_filters/pass_through.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <ros/callback_queue.h>
#include <ros/spinner.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Empty.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "cmhanet/io/image_codec.hpp"
#include "cmhanet/registration/registration.hpp"
#include "cmhanet_ros/display_publisher.hpp"
#include "cmhanet_ros/frame_conversion.hpp"
#include "cmhanet_ros/input_gate.hpp"
#include "cmhanet_ros/input_monitor.hpp"
#include "cmhanet_ros/node_options.hpp"
#include "cmhanet_ros/odometry.hpp"
#include "cmhanet_ros/stamp_policy.hpp"

namespace cmhanet_ros {

class RegistrationNodelet : public nodelet::Nodelet {
 public:
  RegistrationNodelet() = default;
  ~RegistrationNodelet() override;

 private:
  using Image = sensor_msgs::Image;
  using Info = sensor_msgs::CameraInfo;
  using Cloud = sensor_msgs::PointCloud2;
  template <typename Depth>
  using Approx = message_filters::sync_policies::ApproximateTime<Image, Info, Depth>;
  template <typename Depth>
  using Exact = message_filters::sync_policies::ExactTime<Image, Info, Depth>;

  /// A synchronised frame waiting for the worker.
  struct Pending {
    std::shared_ptr<const cmhanet::RgbdFrame> frame;
    ros::Time stamp;
    std::string frame_id;      ///< the moving frame published under odom
    std::string camera_frame;  ///< the frame the points are in (colour, or an unregistered depth camera)
    ros::WallTime arrival;     ///< when the synchronised set reached the node (wall clock)
  };

  void onInit() override;
  using Decoder = sensor_msgs::ImagePtr (*)(const sensor_msgs::CompressedImage&, const std::string&,
                                            const cmhanet::DecodeLimits&);
  /// The limits a compressed image on `topic` is decoded under: max_image_pixels
  /// and the size of its camera_info when one has come.
  cmhanet::DecodeLimits decodeLimits(const std::string& topic);
  /// Builds the registrar; a model that cannot be used falls back to the
  /// classical front end, options it refuses to the defaults (with an error).
  void makeRegistrar();
  /// "" when odom -> `child` may be published; else why not: `child` already has
  /// another parent on tf (a driver's frame), which the node must not take over.
  std::string reparentingProblem(const std::string& child);
  /// Under global_mutex_: drops waiting requests of an earlier odometry generation
  /// and the oldest keyframe checks beyond kMaxWaitingChecks; returns how many
  /// checks the limit dropped.
  size_t dropChecksBehind();
  /// `topic` raw, or its image_transport `transport` (compressed, compressedDepth)
  /// decoded here; either way into `out`, which feeds the synchroniser.
  void subscribeImage(ros::NodeHandle& nh, const std::string& topic, const std::string& transport,
                      ros::Subscriber& subscriber, message_filters::PassThrough<Image>& out, Decoder decode);
  /// Subscribes the inputs the options ask for (images and depth, or a cloud).
  void subscribeInputs(ros::NodeHandle& nh);
  template <typename Depth, typename DepthInput>
  void subscribe(ros::NodeHandle& nh, DepthInput& depth_input);
  void onImages(const sensor_msgs::ImageConstPtr& rgb, const sensor_msgs::CameraInfoConstPtr& info,
                const sensor_msgs::ImageConstPtr& depth);
  void onCloud(const sensor_msgs::ImageConstPtr& rgb, const sensor_msgs::CameraInfoConstPtr& info,
               const sensor_msgs::PointCloud2ConstPtr& cloud);
  template <typename Convert>
  void acceptFrame(const std_msgs::Header& rgb_header, double depth_stamp, const std::string& depth_frame,
                   const std::string& points_frame, Convert&& convert);
  /// depth/camera_info and colour <- depth from tf, for depth in a frame of its
  /// own; nullopt when either is not there. `waiting` then says why the frame
  /// must wait (skipped, not refused): depth/camera_info is published but has not
  /// come yet, or it has and tf cannot relate the two frames yet. Left empty when
  /// nothing publishes depth/camera_info (depth is then taken as registered).
  std::optional<DepthCamera> depthCamera(const std::string& rgb_frame, const std::string& depth_frame,
                                         std::string& waiting);

  void workerLoop();
  void process(const Pending& pending);
  void publishUpdate(const Pending& pending, const OdometryUpdate& update, const BasePose& base,
                     const std::optional<Eigen::Matrix4d>& T_guess_base);
  /// Serves the global requests of one kind, in order (a thread each).
  void globalLoop(GlobalRequest::Kind kind);
  /// One global request (never throws: a failure is logged, a relocalisation answered).
  void serve(const GlobalRequest& request);
  void publishCheck(const GlobalRequest& request, const KeyframeCheck& check);
  void publishRelocalisation(const GlobalRequest& request, const RelocalisationAttempt& attempt);
  /// Adds a checked keyframe to the pose graph and looks for its loop closures;
  /// publishes the map when the graph changed.
  void closeLoops(const GlobalRequest& request, const KeyframeCheck& check);
  /// ~map_path (the graph's keyframes) and ~loop_closures (its closures) in the map frame.
  void publishMap(const ros::Time& stamp);
  /// REP 105's odom <- the tracker's odom (its first camera), under tracker_mutex_.
  Eigen::Matrix4d odomFromFirstCamera();
  /// map -> odom at `stamp` (REP 105) while loop closing is on.
  void publishMapToOdom(const ros::Time& stamp);
  void publishFailure(const ros::Time& stamp, const std::string& message, bool rejected);
  void fillCounters(RegistrationStatus& status) const;  // under stats_mutex_

  bool addKeyframe(AddKeyframe::Request& req, AddKeyframe::Response& res);
  /// ~save_map and ~load_map; `path` "" = map_file.
  bool saveMapService(MapFile::Request& req, MapFile::Response& res);
  bool loadMapService(MapFile::Request& req, MapFile::Response& res);
  /// Loads a saved map into the loop closing; false and `message` saying why when it cannot.
  bool loadMapFile(const std::string& path, std::string& message, uint32_t& keyframes);
  bool registerKeyframes(Register::Request& req, Register::Response& res);
  bool reset(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool resetToPose(ResetPose::Request& req, ResetPose::Response& res);
  bool pause(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);
  bool resume(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);
  bool resetOdom(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);  // rtabmap's name
  /// parent <- child from tf at `stamp` (ros::Time(0): the latest), waiting up to
  /// `wait` seconds; nullopt with tf's reason in `why` when it has none.
  std::optional<Eigen::Matrix4d> lookup(const std::string& parent, const std::string& child, const ros::Time& stamp,
                                        double wait, std::string& why) const;
  /// base <- camera at the frame's stamp from tf; nullopt (and a status) when tf has none.
  std::optional<Eigen::Matrix4d> baseFromCamera(const Pending& pending);
  /// guess_frame_id <- frame_id at the frame's stamp; nullopt (and a warning) when tf has none.
  std::optional<Eigen::Matrix4d> guessedBase(const Pending& pending);
  void resetOdometry(const std::optional<Eigen::Matrix4d>& initial_pose);
  void onWatchdog(const ros::WallTimerEvent& event);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);

  // Counters and last figures (status, diagnostics). Declared first so they are
  // destroyed last.
  std::mutex stats_mutex_;
  uint32_t received_ = 0, processed_ = 0, dropped_ = 0, rejected_ = 0;
  uint32_t refused_stamps_ = 0, restarts_ = 0;  // of rejected_: stamp 0, repeated or older; clock jumps back
  uint32_t lost_ = 0;                           // frames the tracker could not track
  // Keyframe checks by the global front end.
  uint32_t checks_ = 0, disagreements_ = 0, disagreements_kept_ = 0, unverified_ = 0;
  uint32_t relocalisations_ = 0, relocalisation_attempts_ = 0;
  uint32_t checks_skipped_ = 0;                     // waiting checks dropped because the global front end was behind
  cmhanet::odometry::LoopClosureStats loop_stats_;  // a copy: the graph's own lock is held while it is solved
  double last_tracker_seconds_ = 0.0;
  int last_keyframe_id_ = 0;  // what the worker last reported (tracker_ is the worker's)
  double last_latency_ = 0.0, last_stamp_offset_ = 0.0, silent_seconds_ = 0.0;
  /// RegistrationResult::confidence of the last keyframe check or relocalisation.
  double last_global_confidence_ = std::numeric_limits<double>::quiet_NaN();
  std::map<std::string, double> input_rates_;
  std::string last_problem_;
  std::string model_problem_;                       // why the configured model is not in use
  std::string map_problem_;                         // why the map last asked for is not loaded
  std::vector<std::string> parameter_problems_;     // refused parameters, each kept at its default
  std::vector<std::string> unknown_parameters_;     // set under ~ but not this node's
  double last_wall_latency_ = 0.0;                  // arrival to tf, wall clock
  std::optional<bool> depth_registered_;            // the last frame's depth path (none before the first)
  uint32_t trim_countdown_ = 0;                     // watchdog ticks, for returning freed memory
  std::map<std::string, std::string> tf_children_;  // child -> "" (ours to publish) or why not
  TrackingState last_state_ = TrackingState::Initializing;
  bool warned_frame_ids_ = false;

  NodeOptions options_;
  std::unique_ptr<cmhanet::Registrar> registrar_;
  std::unique_ptr<KeyframeStore> store_;
  std::unique_ptr<FrameOdometry> odometry_;
  BaseFrameOdometry base_odometry_;  // the worker's, guarded by tracker_mutex_
  MotionGuess motion_guess_;         // the same
  std::atomic<bool> paused_{false};
  std::mutex tracker_mutex_;  // worker vs reset service
  std::unique_ptr<KeyframeRegistration> keyframe_registration_;
  std::unique_ptr<LoopClosure> loops_;  // fed by the global threads; null while loop_closure is off

  // Inputs: plain subscriptions (raw or image_transport-compressed images,
  // camera_info, a cloud), each through the gate (closed first on destruction)
  // into a pass-through that the synchroniser reads.
  InputGate input_gate_;
  ros::Subscriber rgb_sub_, info_sub_, depth_sub_, cloud_sub_;
  ros::Subscriber depth_info_sub_;  // unregistered depth only: the latest depth/camera_info, not synchronised
  std::mutex depth_info_mutex_;
  sensor_msgs::CameraInfoConstPtr depth_info_;
  std::optional<std::pair<uint32_t, uint32_t>> rgb_info_size_;  // latest rgb/camera_info, under depth_info_mutex_
  message_filters::PassThrough<Image> rgb_in_, depth_in_;
  message_filters::PassThrough<Info> info_in_;
  message_filters::PassThrough<Cloud> cloud_in_;
  std::shared_ptr<void> synchronizer_;  // one of the four policy instantiations
  InputMonitor monitor_;
  StampPolicy stamps_;
  std::vector<std::string> input_topics_;

  // Worker: newest frame only.
  std::thread worker_;
  std::mutex pending_mutex_;
  std::condition_variable pending_cv_;
  std::optional<Pending> pending_;
  bool stopping_ = false;
  std::shared_ptr<const cmhanet::RgbdFrame> latest_frame_;  // for add_keyframe (guarded by pending_mutex_)

  // Global threads, one queue: keyframe checks in order in one (niced: they only
  // confirm poses already out), relocalisations in the other, so that a
  // relocalisation neither waits for the check in progress nor gives way to checks.
  std::thread check_worker_, relocalise_worker_;
  std::mutex global_mutex_;
  std::condition_variable global_cv_;
  std::deque<GlobalRequest> global_queue_;
  bool global_stopping_ = false;
  bool relocalisation_running_ = false;    ///< checks wait meanwhile
  std::optional<GlobalRequest> checking_;  ///< the check in progress

  // Outputs.
  ros::Publisher odom_pub_, status_pub_, correspondences_pub_, markers_pub_, cloud_pub_;
  ros::Publisher map_path_pub_, loop_markers_pub_;
  std::unique_ptr<DisplayPublisher> display_;  // ~path and ~keyframe_cloud, for RViz
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;

  // Services on one queue and thread; the watchdog and diagnostics on another.
  ros::CallbackQueue request_queue_, service_queue_;
  std::unique_ptr<ros::AsyncSpinner> request_spinner_, service_spinner_;
  ros::ServiceServer add_keyframe_srv_, register_srv_, reset_srv_, reset_to_pose_srv_, pause_srv_, resume_srv_;
  // rtabmap_ros names for the same: reset_odom, reset_odom_to_pose, pause_odom, resume_odom.
  ros::ServiceServer reset_odom_srv_, reset_odom_to_pose_srv_, pause_odom_srv_, resume_odom_srv_;
  ros::ServiceServer save_map_srv_, load_map_srv_;
  ros::WallTimer watchdog_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace cmhanet_ros
