// Registrar::rotatedLooks: the network's second look at a pair whose answer was
// rejected, from the source turned about its camera. KPConv's features are not
// rotation invariant; the network was trained with the source turned up to
// 60 deg, and on the synthetic views it misses most pairs turned further.
// Turning the source's points before encoding brings such a pair back within
// what it learned; the matches' source ends are turned back, so everything
// after the match sees the frames as they are.
// Why: doc/decisions/model-rotated-looks.md
#include <Eigen/Geometry>
#include <algorithm>
#include <sstream>
#include <vector>

#include "cmhanet/kdtree.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration.hpp"
#include "cmhanet/stopwatch.hpp"

namespace cmhanet {

namespace {

// The frame as its colour camera sees points turned by `turn` about the depth
// camera's origin: projecting a turned point undoes the turn first, so each point
// keeps its own pixel.
RgbdFrame seenTurned(const RgbdFrame& view, const Eigen::Matrix3d& turn) {
  RgbdFrame turned = view;
  if (view.depth_registered_to_color) {
    turned.color_intrinsics = view.depth_intrinsics;
    turned.T_color_depth = Eigen::Isometry3d::Identity();
  }
  turned.depth_registered_to_color = false;
  turned.T_color_depth.linear() = turned.T_color_depth.linear() * turn.transpose();
  return turned;
}

}  // namespace

std::shared_ptr<const model::FrameEncoding> Registrar::encodeTurned(const PreparedFrame& frame,
                                                                    const Eigen::Matrix3d& turn) const {
  if (turn.isIdentity(0) && frame.encoding) return frame.encoding;
  // Row points times turn^T turn each point.
  return model_->encode(seenTurned(*frame.colour_view, turn),
                        Points(frame.fine.points * turn.transpose().cast<float>()));
}

Correspondences Registrar::matchTurned(const PreparedFrame& source, const PreparedFrame& target,
                                       const Eigen::Matrix3d& source_turn, const Eigen::Matrix3d& target_turn) const {
  Correspondences matches = model_->match(*encodeTurned(source, source_turn), *encodeTurned(target, target_turn));
  // turn^T times a column turns it back.
  const Eigen::Matrix3f source_back = source_turn.transpose().cast<float>();
  const Eigen::Matrix3f target_back = target_turn.transpose().cast<float>();
  for (auto& c : matches) {
    c.source = source_back * c.source;
    c.target = target_back * c.target;
  }
  markPlaneMatches(source, target, matches);
  return matches;
}

bool Registrar::confirmsItself(const PreparedFrame& source, const PreparedFrame& target,
                               const Eigen::Matrix4d& T_target_source) const {
  if (!model_ || !source.colour_view || source.fine.empty() || !target.colour_view || target.fine.empty()) return false;
  // A right answer is a fixed point: with the source turned by half its rotation
  // and the target by the inverse half, the two face each other turned by the
  // answer's error only, well within what the network learned, and it finds the
  // same pose again; neither frame is turned more than half the answer, so a
  // right answer far from the camera's own pose is still found (turning the
  // source alone by all of it would turn it beyond what the network learned). A
  // near miss that passed the test (a sliding fit of bare structure) is pulled
  // elsewhere.
  const Eigen::AngleAxisd whole(Eigen::Matrix3d(T_target_source.topLeftCorner<3, 3>()));
  const Eigen::Matrix3d half = Eigen::AngleAxisd(whole.angle() / 2, whole.axis()).matrix();
  RegistrationResult again;
  again.correspondences = matchTurned(source, target, half, half.transpose());
  const EstimateResult estimate = this->estimate(source, target, again.correspondences);
  if (!estimate.valid) return false;
  again.T_target_source = estimate.T_target_source;
  if (options_.refine_icp && !target.fine.empty()) {
    const PointKdTree target_tree(target.fine.points);
    refineWithIcp(source.fine.points, target, target_tree, again, options_.icp_distances, options_.icp.max_iterations);
  }
  return !posesApart(again.T_target_source, T_target_source, options_.uniqueness.distinct_deg,
                     options_.uniqueness.distinct_m);
}

RegistrationResult Registrar::rotatedLooks(const PreparedFrame& source, const PreparedFrame& target,
                                           RegistrationResult rejected, const UniquenessWaiver* waiver) const {
  if (!source.colour_view || source.fine.empty() || !target.encoding) return rejected;
  const auto start = Clock::now();
  std::vector<RegistrationResult> passed;
  for (int axis = 0; axis < 2; ++axis)
    for (double sign : {-1.0, 1.0}) {
      const double degrees = sign * options_.rotated_looks_deg;
      const Eigen::Matrix3d turn = Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::Unit(axis)).matrix();
      RegistrationResult look;
      look.front_end = rejected.front_end;
      look.correspondences = matchTurned(source, target, turn, Eigen::Matrix3d::Identity());
      const EstimateResult estimate = this->estimate(source, target, look.correspondences);
      if (!estimate.valid) continue;
      std::ostringstream why;
      why << "ok (the source encoded again turned " << degrees << " deg about its camera's "
          << "xy"[axis] << " axis, and again from its answer; the first look: " << rejected.message << ")";
      judgeEstimate(source, target, estimate, look, why.str(), waiver);
      if (look.success) passed.push_back(std::move(look));
    }
  std::stable_sort(passed.begin(), passed.end(), [this](const RegistrationResult& a, const RegistrationResult& b) {
    return evidence(a) > evidence(b);
  });
  const auto confirmed = std::find_if(passed.begin(), passed.end(), [&](const RegistrationResult& look) {
    return confirmsItself(source, target, look.T_target_source);
  });
  rejected.timings.push_back({"rotated looks", secondsSince(start)});
  if (confirmed == passed.end()) {
    rejected.message += "; no look with the source turned " + std::to_string(options_.rotated_looks_deg) +
                        " deg passed" + (passed.empty() ? " either" : " and found its own answer again");
    return rejected;
  }
  // The look's pose replaces the rejected one as the estimate, but is not
  // claimed: on unseen scenes, weights weaker than the shipped ones pass and
  // confirm near-identity near misses this way, and nothing the frames show
  // tells those from right second chances (doc/decisions/model-rotated-looks.md).
  // The fallback, and a caller, treat it as any rejected answer.
  RegistrationResult best = std::move(*confirmed);
  best.success = false;
  best.message =
      "rejected: not claimed, a rotated look's answer (a look passes on one of several more tries, "
      "so it is returned as the estimate but never claimed): " +
      best.message;
  if (passed.size() > 1)
    best.message += " (of " + std::to_string(passed.size()) + " looks that passed, the best evidence confirmed)";
  best.timings = std::move(rejected.timings);
  return best;
}

}  // namespace cmhanet
