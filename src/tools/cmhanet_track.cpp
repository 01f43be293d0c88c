// cmhanet_track: the node's frame-rate odometry (FrameOdometry: dense tracker,
// keyframes, constant velocity) over a dataset's frames, offline and without the
// global front end, with the trajectory error against the ground truth. What
// the tracker is tuned with, on training scenes, before any replay.
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "arguments.hpp"
#include "cmhanet/datasets.hpp"
#include "cmhanet/errors.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet_ros/frame_odometry.hpp"
#include "cmhanet_ros/keyframe_store.hpp"

using namespace cmhanet;

int main(int argc, char** argv) {
  const std::string usage =
      "usage: cmhanet_track --frames DIR [--first N] [--last M] [--step S] [--json FILE]\n"
      "       [--finest-stride K] [--keyframe-trans M] [--keyframe-angle DEG] [--keyframe-inliers F]\n"
      "       [--photometric W]\n"
      "Tracks frames N..M (numbers; every S-th) with the node's dense odometry and prints the trajectory\n"
      "error (both trajectories from the first frame, as the replay report) and the tracker's time.\n";
  const tools::Arguments args(argc, argv, usage,
                              {"frames", "first", "last", "step", "finest-stride", "keyframe-trans", "keyframe-angle",
                               "keyframe-inliers", "photometric", "photometric-levels", "json"},
                              {});
  return tools::runGuarded([&] {
    const auto dataset = openRgbdDataset(args.required("frames"));
    const int first = args.integer("first", 0), last = args.integer("last", 1 << 30), step = args.integer("step", 1, 1);
    cmhanet_ros::FrameOdometryOptions options;
    options.dense.finest_stride = args.integer("finest-stride", options.dense.finest_stride, 1, 8);
    options.dense.photometric_weight = args.number("photometric", options.dense.photometric_weight, 0.0, 0.999);
    options.dense.photometric_levels = args.integer("photometric-levels", options.dense.photometric_levels, 0, 8);
    options.keyframe_delta_trans = args.number("keyframe-trans", options.keyframe_delta_trans, 0.0);
    options.keyframe_delta_angle_deg = args.number("keyframe-angle", options.keyframe_delta_angle_deg, 0.0);
    options.keyframe_min_inlier_fraction =
        args.number("keyframe-inliers", options.keyframe_min_inlier_fraction, 0.0, 1.0);
    cmhanet_ros::KeyframeStore store;
    cmhanet_ros::FrameOdometry odometry(options, store);
    std::optional<Eigen::Matrix4d> truth0, origin;
    std::vector<double> errors, times;
    int frames = 0, lost = 0, keyframes = 0;
    double worst_deg = 0.0;
    for (size_t index = 0; index < dataset->size(); ++index) {
      const int number = dataset->frameNumber(index);
      if (number < first || number > last || (number - first) % step != 0) continue;
      auto frame = std::make_shared<const RgbdFrame>(dataset->load(index));
      if (!frame->pose) throw InputError("pose", "frame " + std::to_string(number) + " has no ground-truth pose");
      const auto start = std::chrono::steady_clock::now();
      const cmhanet_ros::OdometryUpdate u = odometry.track(frame, frame->stamp, "camera");
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      ++frames;
      keyframes += u.new_keyframe;
      if (!u.success) {
        ++lost;
        continue;
      }
      if (!truth0) truth0 = *frame->pose, origin = u.T_odom_frame;
      const Eigen::Matrix4d truth = truth0->inverse() * *frame->pose;
      const Eigen::Matrix4d estimate = origin->inverse() * u.T_odom_frame;
      errors.push_back(translationErrorM(estimate, truth));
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
    std::cout << "tracked " << out["tracked"] << " of " << frames << " frames (" << lost << " lost, " << keyframes
              << " keyframes): RMSE " << out["rmse_m"].get<double>() << " m, worst " << out["worst_m"].get<double>()
              << " m / " << worst_deg << " deg, tracker median " << out["tracker_ms_median"].get<double>()
              << " ms per frame\n";
    if (args.has("json")) std::ofstream(args.text("json", "")) << out.dump(1) << "\n";
    return 0;
  });
}
