// cmhanet_track: the node's frame-rate odometry (FrameOdometry: dense tracker,
// keyframes, constant velocity) over a dataset's frames, offline and without the
// global front end, with the trajectory error against the ground truth. What
// the tracker is tuned with, on training scenes, before any replay.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "arguments.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/io/datasets.hpp"
#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/registration/metrics.hpp"

using namespace cmhanet;

int main(int argc, char** argv) {
  const std::string usage =
      "usage: cmhanet_track --frames DIR [--first N] [--last M] [--step S] [--json FILE]\n"
      "       [--finest-stride K] [--keyframe-trans M] [--keyframe-angle DEG] [--keyframe-inliers F]\n"
      "       [--photometric W] [--steps CSV] [--step-noise-scale S]\n"
      "       [--min-inliers F] [--max-rmse M] [--min-conditioning C]\n"
      "Tracks frames N..M (numbers; every S-th) with the node's dense odometry and prints the trajectory\n"
      "error (both trajectories from the first frame, as the replay report) and the tracker's time.\n"
      "--steps: per tracked frame, its step from its keyframe against the ground truth's (the error\n"
      "as a left perturbation in the keyframe's axes, ROS order) beside the step's size and the\n"
      "tracker's covariance diagonal: what the odometry noise model is fitted on. --step-noise-scale:\n"
      "the model's sigmas times S (0: the tracker's covariance alone). --min-inliers, --max-rmse,\n"
      "--min-conditioning: the tracker's quality test (bench/research/fit_tracker.py fits it).\n";
  const tools::Arguments args(argc, argv, usage,
                              {"frames", "first", "last", "step", "finest-stride", "keyframe-trans", "keyframe-angle",
                               "keyframe-inliers", "photometric", "photometric-levels", "json", "steps",
                               "step-noise-scale", "min-inliers", "max-rmse", "min-conditioning"},
                              {});
  return tools::runGuarded([&] {
    const auto dataset = openRgbdDataset(args.required("frames"));
    const int first = args.integer("first", 0), last = args.integer("last", 1 << 30), step = args.integer("step", 1, 1);
    odometry::FrameOdometryOptions options;
    options.dense.finest_stride = args.integer("finest-stride", options.dense.finest_stride, 1, 8);
    options.dense.photometric_weight = args.number("photometric", options.dense.photometric_weight, 0.0, 0.999);
    options.dense.photometric_levels = args.integer("photometric-levels", options.dense.photometric_levels, 0, 8);
    options.dense.min_inlier_fraction = args.number("min-inliers", options.dense.min_inlier_fraction, 0.0, 1.0);
    options.dense.max_rmse = args.number("max-rmse", options.dense.max_rmse, 0.0);
    options.dense.min_conditioning = args.number("min-conditioning", options.dense.min_conditioning, 0.0);
    options.keyframe_delta_trans = args.number("keyframe-trans", options.keyframe_delta_trans, 0.0);
    options.keyframe_delta_angle_deg = args.number("keyframe-angle", options.keyframe_delta_angle_deg, 0.0);
    options.keyframe_min_inlier_fraction =
        args.number("keyframe-inliers", options.keyframe_min_inlier_fraction, 0.0, 1.0);
    const double noise_scale = args.number("step-noise-scale", 1.0, 0.0);
    for (double* v : {&options.step_noise.trans_m, &options.step_noise.trans_per_m, &options.step_noise.trans_per_rad,
                      &options.step_noise.rot_rad, &options.step_noise.rot_per_rad})
      *v *= noise_scale;
    odometry::KeyframeStore store;
    odometry::FrameOdometry odometry(options, store);
    std::optional<Eigen::Matrix4d> truth0, origin;
    std::vector<double> errors, times, nees;
    int within_2_sigma = 0;
    int frames = 0, lost = 0, keyframes = 0;
    double worst_deg = 0.0;
    std::map<int, Eigen::Matrix4d> keyframe_truth;  // keyframe id -> its frame's ground-truth pose
    std::ofstream steps;
    if (args.has("steps")) {
      steps = tools::openOutput(args.text("steps", ""), "steps");
      steps << "frame,keyframe,step_m,step_deg,ex,ey,ez,eroll,epitch,eyaw,cxx,cyy,czz,croll,cpitch,cyaw\n";
    }
    for (size_t index = 0; index < dataset->size(); ++index) {
      const int number = dataset->frameNumber(index);
      if (number < first || number > last || (number - first) % step != 0) continue;
      auto frame = std::make_shared<const RgbdFrame>(dataset->load(index));
      if (!frame->pose) throw InputError("pose", "frame " + std::to_string(number) + " has no ground-truth pose");
      const auto start = Clock::now();
      const odometry::OdometryUpdate u = odometry.track(frame, frame->stamp, "camera");
      times.push_back(secondsSince(start));
      ++frames;
      keyframes += u.new_keyframe;
      if (!u.success) {
        ++lost;
        continue;
      }
      if (!truth0) truth0 = *frame->pose, origin = u.T_odom_frame;
      if (u.origin) keyframe_truth[u.keyframe_id] = *frame->pose;
      const auto kf = keyframe_truth.find(u.keyframe_id);
      if (steps.is_open() && !u.origin && kf != keyframe_truth.end()) {
        const Eigen::Matrix4d true_step = kf->second.inverse() * *frame->pose;
        const Eigen::Matrix4d D = u.dense.T_target_source * true_step.inverse();  // exp(xi) = estimate * truth^-1
        const Eigen::AngleAxisd r(Eigen::Matrix3d(D.topLeftCorner<3, 3>()));
        const Eigen::Vector3d w = r.angle() * r.axis();
        const Eigen::AngleAxisd step_r(Eigen::Matrix3d(true_step.topLeftCorner<3, 3>()));
        steps << number << "," << u.keyframe_id << "," << true_step.topRightCorner<3, 1>().norm() << ","
              << step_r.angle() * 180.0 / M_PI << "," << D(0, 3) << "," << D(1, 3) << "," << D(2, 3) << "," << w.x()
              << "," << w.y() << "," << w.z();
        for (int k = 0; k < 6; ++k) steps << "," << u.dense.covariance(k, k);
        steps << "\n";
      }
      if (u.new_keyframe && u.request) keyframe_truth[u.request->keyframe_id] = *frame->pose;
      const Eigen::Matrix4d truth = truth0->inverse() * *frame->pose;
      const Eigen::Matrix4d estimate = origin->inverse() * u.T_odom_frame;
      errors.push_back(translationErrorM(estimate, truth));
      // The published covariance against the error it should describe: position
      // error in odom axes (odom is the first frame), per axis and as NEES.
      const Eigen::Vector3d e = estimate.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>();
      const Eigen::Matrix3d C = odometry::positionCovariance(estimate, u.covariance).topLeftCorner<3, 3>();
      if (C.determinant() > 0.0) {
        nees.push_back(e.dot(C.ldlt().solve(e)));
        for (int k = 0; k < 3; ++k) within_2_sigma += std::abs(e(k)) < 2.0 * std::sqrt(C(k, k));
      }
      worst_deg = std::max(worst_deg, rotationErrorDeg(estimate, truth));
    }
    if (errors.empty())
      throw InputError("frames", "no frame in " + std::to_string(first) + ".." + std::to_string(last) + " was tracked");
    double sum_sq = 0.0;
    for (double e : errors) sum_sq += e * e;
    std::vector<double> sorted = times;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    nlohmann::json out = {{"frames", frames},
                          {"tracked", static_cast<int>(errors.size())},
                          {"lost", lost},
                          {"keyframes", keyframes},
                          {"rmse_m", std::sqrt(sum_sq / errors.size())},
                          {"worst_m", *std::max_element(errors.begin(), errors.end())},
                          {"worst_deg", worst_deg},
                          {"tracker_ms_median", 1000.0 * sorted[sorted.size() / 2]}};
    if (!nees.empty()) {
      double sum = 0.0;
      for (double v : nees) sum += v;
      out["position_nees_mean"] = sum / nees.size();  // 3 when the covariance describes the error
      out["position_within_2_sigma"] = within_2_sigma / (3.0 * nees.size());  // 0.95 for a Gaussian
    }
    std::cout << "tracked " << out["tracked"] << " of " << frames << " frames (" << lost << " lost, " << keyframes
              << " keyframes): RMSE " << out["rmse_m"].get<double>() << " m, worst " << out["worst_m"].get<double>()
              << " m / " << worst_deg << " deg, tracker median " << out["tracker_ms_median"].get<double>()
              << " ms per frame\n";
    if (out.contains("position_nees_mean"))
      std::cout << "covariance: " << 100.0 * out["position_within_2_sigma"].get<double>()
                << " % of the position errors (per axis, odom) within 2 sigma (95 if calibrated), mean NEES "
                << out["position_nees_mean"].get<double>() << " (3 if calibrated)\n";
    if (args.has("json")) tools::writeText(args.text("json", ""), out.dump(1) + "\n", "json");
    return 0;
  });
}
