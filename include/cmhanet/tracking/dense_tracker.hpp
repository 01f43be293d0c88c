#pragma once
// Frame-rate tracking on the organized depth image: projective data association
// (a point's partner is whatever the other camera sees at its pixel: no k-d tree),
// point-to-plane Gauss-Newton on a 3-level image pyramid (320x240, 160x120, 80x60
// for a 640x480 camera), normals from the depth image, and a quality test of its
// own (inlier fraction, residual, conditioning). KinectFusion's ICP, as in
// Open3D's RGB-D odometry with the point-to-plane term; the caller brings the
// initial guess (e.g. constant velocity). With colour, a photometric term joins
// the geometric one on the same pairs (Open3D's hybrid RGB-D odometry): the
// intensity at the source pixel against the target's, sub-pixel, where the
// target's image gradient says which way to move. ROS-free.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/point_cloud.hpp"
#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet {

struct DenseTrackerOptions {
  int levels = 3;            ///< pyramid levels after the first halving
  DepthOptions depth;        ///< valid depth range (stride is not used)
  double depth_jump = 0.05;  ///< metres per metre of depth: neighbours farther apart give no normal
  /// Gauss-Newton iterations and association distance (metres) per level, finest first.
  std::vector<int> iterations{4, 6, 10};
  std::vector<double> max_distance{0.04, 0.08, 0.15};
  double max_normal_angle_deg = 30.0;  ///< between a pair's normals
  /// Share of the photometric term in the normal equations (as Open3D's 1 -
  /// lambda_hybrid_depth); 0 = geometry alone. Intensities are in [0, 1]. Chosen
  /// with cmhanet_track on training frames only (redkitchen 0-699): the colour
  /// term brings most trajectories nearer the truth, and the error is flat around
  /// 0.5. Why: doc/decisions/tracker-colour-term.md
  double photometric_weight = 0.5;
  /// The finest levels that use it; the coarser ones, depth alone, keep the wide
  /// basin. 1: the finest level only; a second level is no nearer the truth and
  /// costs much more time. Why: doc/decisions/tracker-colour-term.md
  int photometric_levels = 1;
  double photometric_huber = 0.05;  ///< intensity difference beyond which a pair's weight falls off
  /// Source pixels used while iterating at the finest level: every `finest_stride`-th
  /// in each direction (the coarser levels have already converged near the
  /// answer). Halves the tracker's time at the same trajectory error.
  /// Why: doc/decisions/tracker-colour-term.md
  int finest_stride = 2;
  /// The quality test, at the finest level: share of valid source pixels with a
  /// partner, point-to-plane RMS (metres) and IcpResult-style conditioning.
  double min_inlier_fraction = 0.35;
  double max_rmse = 0.012;
  double min_conditioning = 1e-4;
};

/// One level: vertices and normals (CV_32FC3, camera frame; NaN where invalid),
/// the intensity seen at each depth pixel and its gradient per pixel (CV_32F,
/// [0, 1]; empty without colour and on levels without the colour term, NaN where
/// the colour camera does not see the point) and the intrinsics of that resolution.
struct DepthLevel {
  CameraIntrinsics K;
  cv::Mat vertices, normals;
  cv::Mat intensity, gradient_x, gradient_y;
};

/// Finest level first. Throws InputError where depthInMetres does (an empty or
/// wrongly typed depth image, bad or mismatched intrinsics).
std::vector<DepthLevel> buildDepthPyramid(const RgbdFrame& frame, const DenseTrackerOptions& options = {});

/// The valid vertices of one level as a cloud (normals included), e.g. to show it.
PointCloud vertexCloud(const DepthLevel& level);

struct DenseTrackResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  bool success = false;
  std::string message;           ///< why the quality test failed, or "ok"
  int inliers = 0;               ///< pixels with a partner, finest level
  double inlier_fraction = 0.0;  ///< of the valid source pixels, finest level
  double rmse = 0.0;             ///< finest level, metres
  double conditioning = 0.0;     ///< finest level
  int iterations = 0;            ///< over all levels
  /// ROS order (x, y, z, roll, pitch, yaw), sigma^2 (J^T J)^-1 at the finest level.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

/// Aligns `source` onto `target` (T maps source-camera points into the target
/// camera) from `initial`, coarse to fine. Both pyramids must have the same levels.
DenseTrackResult denseTrack(const std::vector<DepthLevel>& source, const std::vector<DepthLevel>& target,
                            const Eigen::Matrix4d& initial, const DenseTrackerOptions& options = {});

}  // namespace cmhanet
