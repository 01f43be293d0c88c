// Registrar::rotatedLooks: the network's second look at a pair whose answer was
// rejected, from the source turned about its camera. KPConv's features are not
// rotation invariant; the network was trained with the source turned up to
// 60 deg, and on the synthetic views it misses most pairs turned further (models/
// README.md, session 31). Turning the source's points before encoding brings
// such a pair back within what it learned; the matches' source ends are turned
// back, so everything after the match sees the frames as they are.
#include <Eigen/Geometry>
#include <sstream>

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

RegistrationResult Registrar::rotatedLooks(const PreparedFrame& source, const PreparedFrame& target,
                                           RegistrationResult rejected, const UniquenessWaiver* waiver) const {
  if (!source.colour_view || source.fine.empty() || !target.encoding) return rejected;
  const auto start = Clock::now();
  std::optional<RegistrationResult> best;
  int passed = 0;
  for (int axis = 0; axis < 2; ++axis)
    for (double sign : {-1.0, 1.0}) {
      const double degrees = sign * options_.rotated_looks_deg;
      const Eigen::Matrix3d turn = Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::Unit(axis)).matrix();
      // Row points times turn^T turn each point; turn^T times a column turns it back.
      const Eigen::Matrix3f back = turn.transpose().cast<float>();
      const Points turned_points = source.fine.points * back;
      const auto encoding = model_->encode(seenTurned(*source.colour_view, turn), turned_points);
      RegistrationResult look;
      look.front_end = rejected.front_end;
      look.correspondences = model_->match(*encoding, *target.encoding);
      for (auto& c : look.correspondences) c.source = back * c.source;
      markPlaneMatches(source, target, look.correspondences);
      const EstimateResult estimate = this->estimate(source, target, look.correspondences);
      if (!estimate.valid) continue;
      std::ostringstream why;
      why << "ok (the source encoded again turned " << degrees << " deg about its camera's "
          << "xy"[axis] << " axis; the first look: " << rejected.message << ")";
      judgeEstimate(source, target, estimate, look, why.str(), waiver);
      if (!look.success) continue;
      ++passed;
      if (!best || evidence(look) > evidence(*best)) best = std::move(look);
    }
  rejected.timings.push_back({"rotated looks", secondsSince(start)});
  if (!best) {
    rejected.message +=
        "; no look with the source turned " + std::to_string(options_.rotated_looks_deg) + " deg passed either";
    return rejected;
  }
  if (passed > 1) best->message += " (the best evidence of " + std::to_string(passed) + " looks that passed)";
  best->timings = std::move(rejected.timings);
  return *best;
}

}  // namespace cmhanet
