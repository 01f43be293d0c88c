// cmhanet_track: the node's frame-rate odometry (FrameOdometry: dense tracker,
// keyframes, constant velocity) over a dataset's frames, offline, with the
// trajectory error against the ground truth. What the tracker is tuned with, on
// training scenes, before any replay. With --global the node's global work
// (keyframe checks, relocalisations, loop closures) runs too, in sequence after
// each frame instead of in threads of its own: the same answers without the timing.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "arguments.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/core/stopwatch.hpp"
#include "cmhanet/io/datasets.hpp"
#include "cmhanet/odometry/frame_odometry.hpp"
#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/keyframe_store.hpp"
#include "cmhanet/odometry/loop_closure.hpp"
#include "cmhanet/odometry/map_archive.hpp"
#include "cmhanet/odometry/sequential_global.hpp"
#include "cmhanet/registration/metrics.hpp"

using namespace cmhanet;

namespace {

void writeTum(std::ofstream& out, double stamp, const Eigen::Matrix4d& T) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  out << std::fixed << std::setprecision(6) << stamp << " " << T(0, 3) << " " << T(1, 3) << " " << T(2, 3) << " "
      << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
}

}  // namespace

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
      "--min-conditioning: the tracker's quality test (bench/research/fit_tracker.py fits it).\n"
      "--global: also the node's keyframe checks and relocalisations by the global front end\n"
      "(registration options below), and with --loop-closure its loop closing: the map's RMSE too\n"
      "(--loop-min-travel M, --loop-search-radius M: the node's loop_min_travel, loop_search_radius).\n"
      "--tum PREFIX: PREFIX.truth.tum, PREFIX.odom.tum (and with loop closing PREFIX.map.tum, each frame\n"
      "placed by its keyframe in the final map) in the TUM benchmark's format.\n"
      "--save-map DIR: with loop closing, the final map as the node's ~save_map writes it; --map DIR:\n"
      "a saved map to localise in first (the node's map_file).\n" +
      tools::registrationUsage();
  const tools::Arguments args(argc, argv, usage,
                              tools::merged({"frames",
                                             "first",
                                             "last",
                                             "step",
                                             "finest-stride",
                                             "keyframe-trans",
                                             "keyframe-angle",
                                             "keyframe-inliers",
                                             "photometric",
                                             "photometric-levels",
                                             "json",
                                             "steps",
                                             "step-noise-scale",
                                             "min-inliers",
                                             "max-rmse",
                                             "min-conditioning",
                                             "tum",
                                             "loop-min-travel",
                                             "loop-search-radius",
                                             "save-map",
                                             "map"},
                                            tools::kRegistrationOptions),
                              tools::merged({"global", "loop-closure"}, tools::kRegistrationSwitches));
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
    std::unique_ptr<Registrar> registrar;
    if (args.has("global") || args.has("loop-closure"))
      registrar = std::make_unique<Registrar>(tools::registrationOptions(args));
    odometry::KeyframeStore store(100, [&registrar](const std::shared_ptr<const PreparedFrame>& f) {
      return registrar ? registrar->forStorage(f) : f;
    });
    odometry::FrameOdometry odometry(options, store);
    std::unique_ptr<odometry::KeyframeRegistration> keyframes;
    std::unique_ptr<odometry::LoopClosure> loops;
    std::optional<odometry::SequentialGlobal> global;
    if (registrar) {
      odometry::KeyframeRegistrationOptions keyframe_options;
      keyframe_options.keep_sources = args.has("loop-closure");
      keyframes = std::make_unique<odometry::KeyframeRegistration>(*registrar, store, keyframe_options);
      if (args.has("loop-closure")) {
        odometry::LoopClosureOptions loop_options;
        loop_options.step_noise = options.step_noise;
        loop_options.min_travel_m = args.number("loop-min-travel", loop_options.min_travel_m, 0.0);
        loop_options.search_radius_m = args.number("loop-search-radius", loop_options.search_radius_m, 0.0);
        loops = std::make_unique<odometry::LoopClosure>(*registrar, store, loop_options);
        if (args.has("map")) loops->loadMap(odometry::loadMap(args.text("map", ""), odometry::modelHashOf(*registrar)));
      } else if (args.has("map") || args.has("save-map")) {
        throw InputError("map", "--map and --save-map need --loop-closure");
      }
      global.emplace(*keyframes, loops.get(), odometry);
    }
    std::ofstream tum_truth, tum_odom, tum_map;
    if (args.has("tum")) {
      const std::string prefix = args.text("tum", "");
      tum_truth = tools::openOutput(prefix + ".truth.tum", "tum");
      tum_odom = tools::openOutput(prefix + ".odom.tum", "tum");
      if (loops) tum_map = tools::openOutput(prefix + ".map.tum", "tum");
      // Written at the end: each frame placed by the final map.
    }
    /// Per tracked frame: its stamp, ground truth, keyframe, pose from it, and where the map had it then.
    struct Placed {
      double stamp;
      Eigen::Matrix4d truth, T_keyframe_frame, T_map_online;
      int keyframe_id;
    };
    std::vector<Placed> placed;
    std::optional<Eigen::Matrix4d> truth0, origin;
    std::vector<double> errors, times, nees;
    int within_2_sigma = 0;
    int frames = 0, lost = 0, keyframe_count = 0;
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
      keyframe_count += u.new_keyframe;
      if (global && u.request) global->serve(*u.request);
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
      if (tum_truth.is_open()) writeTum(tum_truth, frame->stamp, *frame->pose);
      if (tum_odom.is_open()) writeTum(tum_odom, frame->stamp, u.T_odom_frame);
      if (loops)
        placed.push_back({frame->stamp, truth, u.T_odom_keyframe.inverse() * u.T_odom_frame,
                          loops->mapFromOdom() * u.T_odom_frame, u.keyframe_id});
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
                          {"keyframes", keyframe_count},
                          {"rmse_m", std::sqrt(sum_sq / errors.size())},
                          {"worst_m", *std::max_element(errors.begin(), errors.end())},
                          {"worst_deg", worst_deg},
                          {"tracker_ms_median", 1000.0 * sorted[sorted.size() / 2]}};
    if (global) out["relocalisations"] = global->relocalisations();
    if (loops) {
      // The final map places each frame by its keyframe (where the map had it
      // then, when its keyframe never reached the graph).
      const auto map_poses = loops->mapPoses();
      double map_sq = 0.0;
      std::optional<Eigen::Matrix4d> map_origin;
      for (const Placed& p : placed) {
        const auto kf = map_poses.find(p.keyframe_id);
        const Eigen::Matrix4d T_map_frame =
            kf != map_poses.end() ? Eigen::Matrix4d(kf->second.T_map_keyframe * p.T_keyframe_frame) : p.T_map_online;
        if (!map_origin) map_origin = T_map_frame;
        map_sq += std::pow(translationErrorM(map_origin->inverse() * T_map_frame, p.truth), 2);
        if (tum_map.is_open()) writeTum(tum_map, p.stamp, T_map_frame);
      }
      const odometry::LoopClosureStats stats = loops->stats();
      out["map_rmse_m"] = std::sqrt(map_sq / placed.size());
      if (stats.map_keyframes > 0) {
        // When the session was localised in the loaded map: seconds after the first frame.
        const auto localised = map_poses.find(stats.localised_keyframe);
        out["loaded_map"] = {{"keyframes", stats.map_keyframes},
                             {"localised", stats.localised},
                             {"registrations_to_localise", stats.localisation_attempts},
                             {"localised_after_s", stats.localised && localised != map_poses.end() && !placed.empty()
                                                       ? localised->second.stamp - placed.front().stamp
                                                       : -1.0}};
      }
      if (args.has("save-map")) {
        const odometry::SavedMap map = loops->exportMap(odometry::modelHashOf(*registrar));
        odometry::saveMap(map, args.text("save-map", ""));
        out["saved_map_keyframes"] = map.keyframes.size();
      }
      // Every closure in the final graph against the ground truth (15 deg / 0.3 m).
      int wrong = 0;
      for (const auto& closure : loops->closures()) {
        const auto from = keyframe_truth.find(closure.from), to = keyframe_truth.find(closure.to);
        if (from != keyframe_truth.end() && to != keyframe_truth.end() &&
            !isRegistered(closure.T_from_to, from->second.inverse() * to->second))
          ++wrong;
      }
      out["loop_closures"] = {{"wrong", wrong},
                              {"candidates", stats.candidates},
                              {"verified", stats.verified},
                              {"accepted", stats.accepted},
                              {"rejected", stats.rejected},
                              {"keyframes_in_graph", stats.keyframes},
                              {"max_solve_ms", 1000.0 * stats.max_solve_seconds}};
      std::cout << "loop closing: " << stats.candidates << " candidates, " << stats.verified << " verified, "
                << stats.accepted << " accepted (" << wrong << " wrong by the ground truth), " << stats.rejected
                << " rejected by the graph; longest solve " << 1000.0 * stats.max_solve_seconds << " ms ("
                << stats.keyframes << " keyframes); map RMSE " << out["map_rmse_m"].get<double>() << " m\n";
    }
    if (!nees.empty()) {
      double sum = 0.0;
      for (double v : nees) sum += v;
      out["position_nees_mean"] = sum / nees.size();  // 3 when the covariance describes the error
      out["position_within_2_sigma"] = within_2_sigma / (3.0 * nees.size());  // 0.95 for a Gaussian
    }
    std::cout << "tracked " << out["tracked"] << " of " << frames << " frames (" << lost << " lost, " << keyframe_count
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
