// cmhanet_tracker_quality: what the dense tracker's quality test is fitted on.
// For anchor frames of a dataset and several gaps, it tracks frame n+gap onto
// frame n (the keyframe) with the quality test switched off, from two starts
// (no motion, and the previous gap's true motion: the tracker's constant-
// velocity prediction), and writes one row per attempt: the test's inputs
// (inlier fraction, residual, conditioning) beside the true error of the
// answer. bench/research/fit_tracker.py picks the thresholds from these rows.
#include <Eigen/Geometry>
#include <algorithm>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include "arguments.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/datasets.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/tracking/dense_tracker.hpp"

using namespace cmhanet;

int main(int argc, char** argv) {
  const std::string usage =
      "usage: cmhanet_tracker_quality --frames DIR --csv FILE [--first N] [--last M] [--anchor-every K]\n"
      "       [--gaps CSV]\n"
      "Tracks frame n+gap onto frame n for every K-th frame n in N..M and every gap (frame numbers;\n"
      "default 1,2,4,8,16,32,64), from no motion and from the previous gap's true motion, with the\n"
      "quality test off, and writes per attempt: gap, start, inlier_fraction, rmse, conditioning and\n"
      "the answer's true error (error_m, error_deg) beside the true step (step_m, step_deg).\n";
  const tools::Arguments args(argc, argv, usage, {"frames", "csv", "first", "last", "anchor-every", "gaps"}, {});
  return tools::runGuarded([&] {
    const auto dataset = openRgbdDataset(args.required("frames"));
    const int first = args.integer("first", 0), last = args.integer("last", 1 << 30);
    const int every = args.integer("anchor-every", 10, 1);
    std::vector<int> gaps;
    std::stringstream list(args.text("gaps", "1,2,4,8,16,32,64"));
    for (std::string g; std::getline(list, g, ',');) gaps.push_back(args.integerFrom("--gaps", g, 1, 1 << 20));

    DenseTrackerOptions options;  // the node's, with the test itself off
    options.min_inlier_fraction = 0.0;
    options.max_rmse = std::numeric_limits<double>::infinity();
    options.min_conditioning = 0.0;
    std::map<int, size_t> index_of;
    for (size_t i = 0; i < dataset->size(); ++i) index_of[dataset->frameNumber(i)] = i;
    std::map<int, std::pair<std::vector<DepthLevel>, Eigen::Matrix4d>> cache;  // frame number -> pyramid, pose
    const auto frame = [&](int number) -> const std::pair<std::vector<DepthLevel>, Eigen::Matrix4d>& {
      auto it = cache.find(number);
      if (it != cache.end()) return it->second;
      const RgbdFrame f = dataset->load(index_of.at(number));
      if (!f.pose) throw InputError("pose", "frame " + std::to_string(number) + " has no ground-truth pose");
      return cache.emplace(number, std::make_pair(buildDepthPyramid(f, options), *f.pose)).first->second;
    };

    std::ofstream csv(args.required("csv"));
    csv << "target,source,gap,start,inlier_fraction,rmse,conditioning,error_m,error_deg,step_m,step_deg\n";
    int rows = 0;
    const int widest = *std::max_element(gaps.begin(), gaps.end());
    for (const auto& [number, unused] : index_of) {
      (void)unused;
      if (number < first || number > last || (number - first) % every != 0) continue;
      // Anchors ascend: frames before the widest gap back are done with.
      cache.erase(cache.begin(), cache.lower_bound(number - widest));
      for (int gap : gaps) {
        if (!index_of.count(number + gap) || number + gap > last) continue;
        const auto& [target, target_pose] = frame(number);
        const auto& [source, source_pose] = frame(number + gap);
        const Eigen::Matrix4d truth = target_pose.inverse() * source_pose;  // source camera -> target camera
        std::vector<std::pair<const char*, Eigen::Matrix4d>> starts{{"still", Eigen::Matrix4d::Identity()}};
        if (index_of.count(number - gap) && number - gap >= first) {
          const Eigen::Matrix4d before = frame(number - gap).second;
          starts.emplace_back("velocity", before.inverse() * target_pose);  // the last gap's motion again
        }
        const Eigen::AngleAxisd step_r(Eigen::Matrix3d(truth.topLeftCorner<3, 3>()));
        for (const auto& [name, start] : starts) {
          const DenseTrackResult r = denseTrack(source, target, start, options);
          csv << number << "," << number + gap << "," << gap << "," << name << "," << r.inlier_fraction << "," << r.rmse
              << "," << r.conditioning << "," << translationErrorM(r.T_target_source, truth) << ","
              << rotationErrorDeg(r.T_target_source, truth) << "," << truth.topRightCorner<3, 1>().norm() << ","
              << step_r.angle() * 180.0 / M_PI << "\n";
          ++rows;
        }
      }
    }
    std::cout << rows << " attempts written to " << args.required("csv") << "\n";
    return 0;
  });
}
