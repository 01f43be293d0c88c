#include "cmhanet/tracking/dense_tracker.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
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

// 2x2 blocks -> the mean of their valid values.
cv::Mat halveIntensity(const cv::Mat& g) {
  cv::Mat out(g.rows / 2, g.cols / 2, CV_32F);
  for (int v = 0; v < out.rows; ++v)
    for (int u = 0; u < out.cols; ++u) {
      float sum = 0.f;
      int n = 0;
      for (int dv = 0; dv < 2; ++dv)
        for (int du = 0; du < 2; ++du) {
          const float x = g.at<float>(2 * v + dv, 2 * u + du);
          if (std::isfinite(x)) sum += x, ++n;
        }
      out.at<float>(v, u) = n ? sum / n : kNaN;
    }
  return out;
}

// Bilinear lookup at a sub-pixel position; false outside the image or next to an invalid value.
bool bilinear(const cv::Mat& m, double x, double y, float& out) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return false;
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float* r0 = m.ptr<float>(y0) + x0;
  const float* r1 = m.ptr<float>(y0 + 1) + x0;
  out = (1.f - ay) * ((1.f - ax) * r0[0] + ax * r0[1]) + ay * ((1.f - ax) * r1[0] + ax * r1[1]);
  return std::isfinite(out);
}

// Grey levels in [0, 1] on the depth image's pixel grid: the colour image itself
// when depth is registered to it, else each depth pixel's point looked up in the
// colour camera through the extrinsic (NaN where that camera does not see it).
// Empty without colour.
cv::Mat intensityOnDepthGrid(const RgbdFrame& frame, const cv::Mat& z) {
  if (frame.color.empty() || frame.color.type() != CV_8UC3) return {};
  cv::Mat grey;
  cv::cvtColor(frame.color, grey, cv::COLOR_RGB2GRAY);
  grey.convertTo(grey, CV_32F, 1.0 / 255.0);
  if (frame.depth_registered_to_color) return grey.size() == z.size() ? grey : cv::Mat();
  const CameraIntrinsics &K = frame.depth_intrinsics, &C = frame.color_intrinsics;
  const Eigen::Matrix3d R = frame.T_color_depth.rotation();
  const Eigen::Vector3d t = frame.T_color_depth.translation();
  cv::Mat out(z.size(), CV_32F, cv::Scalar(kNaN));
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const float d = z.at<float>(v, u);
      if (!std::isfinite(d)) continue;
      const Eigen::Vector3d c = R * Eigen::Vector3d((u - K.cx) / K.fx * d, (v - K.cy) / K.fy * d, d) + t;
      if (!(c.z() > 1e-3)) continue;
      float g;
      if (bilinear(grey, C.fx * c.x() / c.z() + C.cx, C.fy * c.y() / c.z() + C.cy, g)) out.at<float>(v, u) = g;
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

DepthLevel makeLevel(const cv::Mat& z, const cv::Mat& intensity, const CameraIntrinsics& K, double depth_jump) {
  DepthLevel level;
  level.K = K;
  if (!intensity.empty()) {
    level.intensity = intensity;
    // Sobel over 8: grey levels per pixel. NaN spreads to the neighbours of an invalid value.
    cv::Sobel(intensity, level.gradient_x, CV_32F, 1, 0, 3, 1.0 / 8.0);
    cv::Sobel(intensity, level.gradient_y, CV_32F, 0, 1, 3, 1.0 / 8.0);
  }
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
  detail::NormalEquations eq;     // point-to-plane: the quality test and the covariance read it
  detail::NormalEquations photo;  // intensity, on the same pairs
  double sum_difference = 0.0;    // of target minus source intensity: the next pass's brightness offset
  int valid_source = 0;           // source pixels with a normal, in front of the target camera
};

// The intensity residual of a pair (target at the sub-pixel projection x, y of p
// minus the source's own) and its Jacobian: the target's gradient through the
// projection, g = d(pixel)/dp^T grad, J = [p x g, g] as for point-to-plane.
// `offset`: the two images' mean brightness difference (auto exposure), taken out.
void addPhotometric(const DepthLevel& source, const DepthLevel& target, int u, int v, const Eigen::Vector3d& p,
                    double x, double y, double huber, double offset, Association& a) {
  const float own = source.intensity.at<float>(v, u);
  float seen, gx, gy;
  if (!std::isfinite(own) || !bilinear(target.intensity, x, y, seen) || !bilinear(target.gradient_x, x, y, gx) ||
      !bilinear(target.gradient_y, x, y, gy))
    return;
  const CameraIntrinsics& K = target.K;
  const double iz = 1.0 / p.z();
  const Eigen::Vector3d g(gx * K.fx * iz, gy * K.fy * iz, -(gx * K.fx * p.x() + gy * K.fy * p.y()) * iz * iz);
  detail::Vector6d J;
  J << p.cross(g), g;
  a.sum_difference += static_cast<double>(seen) - own;
  const double r = static_cast<double>(seen) - own - offset;
  a.photo.addRow(J, r, std::abs(r) <= huber ? 1.0 : huber / std::abs(r));
}

// Every source pixel with a normal, moved by T and projected into the target
// image; a pair when the target pixel has a vertex and normal within the distance
// and angle limits.
Association associate(const DepthLevel& source, const DepthLevel& target, const Eigen::Matrix4d& T, double max_distance,
                      double min_cos, int stride = 1, double huber = -1.0, double offset = 0.0) {
  const bool photometric = huber > 0.0 && !source.intensity.empty() && !target.intensity.empty();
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
      const double xs = K.fx * p.x() / p.z() + K.cx, ys = K.fy * p.y() / p.z() + K.cy;
      const int x = static_cast<int>(std::lround(xs));
      const int y = static_cast<int>(std::lround(ys));
      if (x < 0 || y < 0 || x >= target.vertices.cols || y >= target.vertices.rows) continue;
      const cv::Vec3f& nt = target.normals.at<cv::Vec3f>(y, x);
      if (!std::isfinite(nt[0])) continue;
      const Eigen::Vector3d q = vec(target.vertices.at<cv::Vec3f>(y, x)), n = vec(nt);
      if ((p - q).squaredNorm() > max_sq || (R * vec(ns)).dot(n) < min_cos) continue;
      a.eq.add(p, q, n);
      if (photometric) addPhotometric(source, target, u, v, p, xs, ys, huber, offset, a);
    }
  return a;
}

}  // namespace

std::vector<DepthLevel> buildDepthPyramid(const RgbdFrame& frame, const DenseTrackerOptions& options) {
  if (options.levels < 1) throw InputError("levels", "need at least one pyramid level");
  cv::Mat z = depthInMetres(frame, options.depth);
  cv::Mat grey = options.photometric_weight > 0.0 ? intensityOnDepthGrid(frame, z) : cv::Mat();
  CameraIntrinsics K = frame.depth_intrinsics;
  std::vector<DepthLevel> pyramid;
  const bool registered_grey = frame.depth_registered_to_color;  // no NaN: OpenCV's area halving will do
  for (int level = 0; level < options.levels; ++level) {
    z = halve(z);  // 640x480 -> 320x240 first: the finest level is half the sensor's
    // Grey levels only where the colour term runs (the finest levels).
    if (level >= options.photometric_levels) grey.release();
    if (!grey.empty() && registered_grey)
      cv::resize(grey, grey, cv::Size(grey.cols / 2, grey.rows / 2), 0, 0, cv::INTER_AREA);
    else if (!grey.empty())
      grey = halveIntensity(grey);
    K = halve(K);
    pyramid.push_back(makeLevel(z, grey, K, options.depth_jump));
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

namespace {

// Coarse to fine from `initial`, then the quality test on every finest pixel.
DenseTrackResult trackOnce(const std::vector<DepthLevel>& source, const std::vector<DepthLevel>& target,
                           const Eigen::Matrix4d& initial, const DenseTrackerOptions& options, bool photometric) {
  const double min_cos = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  const auto setting = [](const auto& values, size_t level) { return values[std::min(level, values.size() - 1)]; };
  DenseTrackResult result;
  result.T_target_source = initial;
  double offset = 0.0;  // brightness, target minus source, from the previous pass
  for (size_t level = source.size(); level-- > 0;) {
    const double distance = setting(options.max_distance, level);
    const bool with_colour = photometric && static_cast<int>(level) < options.photometric_levels;
    for (int it = 0; it < setting(options.iterations, level); ++it) {
      const int stride = level == 0 ? std::max(1, options.finest_stride) : 1;
      const Association a = associate(source[level], target[level], result.T_target_source, distance, min_cos, stride,
                                      with_colour ? options.photometric_huber : -1.0, offset);
      if (a.photo.count > 0) offset = a.sum_difference / a.photo.count;
      const detail::Vector6d xi =
          a.photo.count > 0 ? detail::solveStep(a.eq, a.photo, options.photometric_weight) : detail::solveStep(a.eq);
      ++result.iterations;
      if (!xi.allFinite()) break;
      result.T_target_source = detail::exponential(xi) * result.T_target_source;
      if (xi.norm() < 1e-6) break;
    }
  }
  // Every pixel for the quality test and the covariance: geometry alone, so that
  // the test means the same with and without colour.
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

}  // namespace

DenseTrackResult denseTrack(const std::vector<DepthLevel>& source, const std::vector<DepthLevel>& target,
                            const Eigen::Matrix4d& initial, const DenseTrackerOptions& options) {
  if (source.empty() || source.size() != target.size())
    throw InputError("pyramid", "source and target need the same, non-zero number of levels");
  const bool colour = options.photometric_weight > 0.0 && !source[0].intensity.empty() && !target[0].intensity.empty();
  DenseTrackResult result = trackOnce(source, target, initial, options, colour);
  if (result.success || !colour) return result;
  // The colour term can pull a pair off where colour and depth disagree (colour
  // not registered to depth, a large view change, exposure): the depth alone
  // gets its say before the frame is called lost.
  DenseTrackResult depth_alone = trackOnce(source, target, initial, options, false);
  if (!depth_alone.success) return result;
  depth_alone.iterations += result.iterations;
  depth_alone.message = "ok (depth alone: with colour, " + result.message + ")";
  return depth_alone;
}

}  // namespace cmhanet
