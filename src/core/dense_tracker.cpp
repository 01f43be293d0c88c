#include "cmhanet/dense_tracker.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "cmhanet/depth_projection.hpp"
#include "cmhanet/errors.hpp"
#include "point_to_plane.hpp"

namespace cmhanet {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// 2x2 blocks -> one pixel: the mean of the valid depths within 3 cm of the
// block's nearest (an edge pixel keeps the foreground, never a blend).
cv::Mat halve(const cv::Mat& z) {
  cv::Mat out(z.rows / 2, z.cols / 2, CV_32F);
  for (int v = 0; v < out.rows; ++v) {
    for (int u = 0; u < out.cols; ++u) {
      float values[4], nearest = std::numeric_limits<float>::infinity();
      int n = 0;
      for (int dv = 0; dv < 2; ++dv)
        for (int du = 0; du < 2; ++du) {
          const float d = z.at<float>(2 * v + dv, 2 * u + du);
          if (std::isfinite(d)) values[n++] = d, nearest = std::min(nearest, d);
        }
      float sum = 0.f;
      int used = 0;
      for (int k = 0; k < n; ++k)
        if (values[k] - nearest < 0.03f) sum += values[k], ++used;
      out.at<float>(v, u) = used ? sum / used : kNaN;
    }
  }
  return out;
}

CameraIntrinsics halve(const CameraIntrinsics& K) {
  CameraIntrinsics h = K;
  h.fx = K.fx / 2, h.fy = K.fy / 2;
  h.cx = (K.cx + 0.5) / 2 - 0.5, h.cy = (K.cy + 0.5) / 2 - 0.5;
  h.width = K.width / 2, h.height = K.height / 2;
  return h;
}

DepthLevel makeLevel(const cv::Mat& z, const CameraIntrinsics& K, double depth_jump) {
  DepthLevel level;
  level.K = K;
  level.vertices = cv::Mat(z.rows, z.cols, CV_32FC3, cv::Scalar::all(kNaN));
  level.normals = cv::Mat(z.rows, z.cols, CV_32FC3, cv::Scalar::all(kNaN));
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const float d = z.at<float>(v, u);
      if (std::isfinite(d))
        level.vertices.at<cv::Vec3f>(v, u) =
            cv::Vec3f(static_cast<float>((u - K.cx) / K.fx) * d, static_cast<float>((v - K.cy) / K.fy) * d, d);
    }
  // Normals from central differences, where all four neighbours lie on one surface.
  for (int v = 1; v + 1 < z.rows; ++v)
    for (int u = 1; u + 1 < z.cols; ++u) {
      const float d = z.at<float>(v, u);
      if (!std::isfinite(d)) continue;
      const float limit = static_cast<float>(depth_jump) * d;
      const float l = z.at<float>(v, u - 1), r = z.at<float>(v, u + 1), t = z.at<float>(v - 1, u),
                  b = z.at<float>(v + 1, u);
      if (!(std::abs(l - d) < limit && std::abs(r - d) < limit && std::abs(t - d) < limit && std::abs(b - d) < limit))
        continue;  // NaN neighbours fail the comparison too
      const cv::Vec3f dx = level.vertices.at<cv::Vec3f>(v, u + 1) - level.vertices.at<cv::Vec3f>(v, u - 1);
      const cv::Vec3f dy = level.vertices.at<cv::Vec3f>(v + 1, u) - level.vertices.at<cv::Vec3f>(v - 1, u);
      cv::Vec3f n = dx.cross(dy);
      const float norm = static_cast<float>(cv::norm(n));
      if (!(norm > 0.f)) continue;
      n /= norm;
      if (n.dot(level.vertices.at<cv::Vec3f>(v, u)) > 0.f) n = -n;  // towards the camera
      level.normals.at<cv::Vec3f>(v, u) = n;
    }
  return level;
}

Eigen::Vector3d vec(const cv::Vec3f& x) { return Eigen::Vector3d(x[0], x[1], x[2]); }

struct Association {
  detail::NormalEquations eq;
  int valid_source = 0;  // source pixels with a normal, in front of the target camera
};

// Every source pixel with a normal, moved by T and projected into the target
// image; a pair when the target pixel has a vertex and normal within the distance
// and angle limits.
Association associate(const DepthLevel& source, const DepthLevel& target, const Eigen::Matrix4d& T, double max_distance,
                      double min_cos, int stride = 1) {
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  const double max_sq = max_distance * max_distance;
  const CameraIntrinsics& K = target.K;
  Association a;
  for (int v = 0; v < source.vertices.rows; v += stride)
    for (int u = 0; u < source.vertices.cols; u += stride) {
      const cv::Vec3f& ns = source.normals.at<cv::Vec3f>(v, u);
      if (!std::isfinite(ns[0])) continue;
      const Eigen::Vector3d p = R * vec(source.vertices.at<cv::Vec3f>(v, u)) + t;
      if (!(p.z() > 1e-3)) continue;
      ++a.valid_source;
      const int x = static_cast<int>(std::lround(K.fx * p.x() / p.z() + K.cx));
      const int y = static_cast<int>(std::lround(K.fy * p.y() / p.z() + K.cy));
      if (x < 0 || y < 0 || x >= target.vertices.cols || y >= target.vertices.rows) continue;
      const cv::Vec3f& nt = target.normals.at<cv::Vec3f>(y, x);
      if (!std::isfinite(nt[0])) continue;
      const Eigen::Vector3d q = vec(target.vertices.at<cv::Vec3f>(y, x)), n = vec(nt);
      if ((p - q).squaredNorm() > max_sq || (R * vec(ns)).dot(n) < min_cos) continue;
      a.eq.add(p, q, n);
    }
  return a;
}

}  // namespace

std::vector<DepthLevel> buildDepthPyramid(const RgbdFrame& frame, const DenseTrackerOptions& options) {
  if (options.levels < 1) throw InputError("levels", "need at least one pyramid level");
  cv::Mat z = depthInMetres(frame, options.depth);
  CameraIntrinsics K = frame.depth_intrinsics;
  std::vector<DepthLevel> pyramid;
  for (int level = 0; level < options.levels; ++level) {
    z = halve(z);  // 640x480 -> 320x240 first: the finest level is half the sensor's
    K = halve(K);
    pyramid.push_back(makeLevel(z, K, options.depth_jump));
  }
  return pyramid;
}

PointCloud vertexCloud(const DepthLevel& level) {
  std::vector<int> valid;
  for (int i = 0; i < static_cast<int>(level.vertices.total()); ++i)
    if (std::isfinite(level.vertices.at<cv::Vec3f>(i)[2]) && std::isfinite(level.normals.at<cv::Vec3f>(i)[2]))
      valid.push_back(i);
  PointCloud cloud;
  cloud.points.resize(static_cast<Eigen::Index>(valid.size()), 3);
  cloud.normals.resize(cloud.points.rows(), 3);
  for (size_t k = 0; k < valid.size(); ++k) {
    const cv::Vec3f& p = level.vertices.at<cv::Vec3f>(valid[k]);
    const cv::Vec3f& n = level.normals.at<cv::Vec3f>(valid[k]);
    cloud.points.row(static_cast<Eigen::Index>(k)) << p[0], p[1], p[2];
    cloud.normals.row(static_cast<Eigen::Index>(k)) << n[0], n[1], n[2];
  }
  return cloud;
}

DenseTrackResult denseTrack(const std::vector<DepthLevel>& source, const std::vector<DepthLevel>& target,
                            const Eigen::Matrix4d& initial, const DenseTrackerOptions& options) {
  if (source.empty() || source.size() != target.size())
    throw InputError("pyramid", "source and target need the same, non-zero number of levels");
  const double min_cos = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  const auto setting = [](const auto& values, size_t level) { return values[std::min(level, values.size() - 1)]; };
  DenseTrackResult result;
  result.T_target_source = initial;
  for (size_t level = source.size(); level-- > 0;) {
    const double distance = setting(options.max_distance, level);
    for (int it = 0; it < setting(options.iterations, level); ++it) {
      const int stride = level == 0 ? std::max(1, options.finest_stride) : 1;
      const Association a = associate(source[level], target[level], result.T_target_source, distance, min_cos, stride);
      const detail::Vector6d xi = detail::solveStep(a.eq);
      ++result.iterations;
      if (!xi.allFinite()) break;
      result.T_target_source = detail::exponential(xi) * result.T_target_source;
      if (xi.norm() < 1e-6) break;
    }
  }
  // Every pixel for the quality test and the covariance.
  const Association final_pass =
      associate(source[0], target[0], result.T_target_source, setting(options.max_distance, 0), min_cos);
  const auto& eq = final_pass.eq;
  result.inlier_fraction = final_pass.valid_source ? static_cast<double>(eq.count) / final_pass.valid_source : 0.0;
  result.rmse = eq.count ? std::sqrt(eq.sum_sq / eq.count) : 0.0;
  result.inliers = static_cast<int>(eq.count);
  result.conditioning = detail::conditioning(eq);
  result.covariance = detail::covariance(eq);
  if (result.inlier_fraction < options.min_inlier_fraction)
    result.message = "lost: " + std::to_string(result.inlier_fraction) + " of the pixels have a partner (need " +
                     std::to_string(options.min_inlier_fraction) + ")";
  else if (result.rmse > options.max_rmse)
    result.message =
        "lost: residual " + std::to_string(result.rmse) + " m (at most " + std::to_string(options.max_rmse) + ")";
  else if (result.conditioning < options.min_conditioning)
    result.message = "degenerate: conditioning " + std::to_string(result.conditioning) +
                     " (the geometry lets the pose slide; need " + std::to_string(options.min_conditioning) + ")";
  else
    result.success = true, result.message = "ok";
  return result;
}

}  // namespace cmhanet
