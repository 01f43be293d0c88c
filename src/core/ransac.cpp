#include <algorithm>
#include <cmath>

#include "cmhanet/estimation/estimators.hpp"

namespace cmhanet {

namespace {

// splitmix64: a cheap, seedable generator so iteration k draws the same sample
// whatever the thread count (results do not depend on scheduling).
uint64_t splitmix(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

bool drawSample(uint64_t seed, int n, int sample[3]) {
  uint64_t state = seed;
  for (int s = 0; s < 3; ++s) {
    sample[s] = static_cast<int>(splitmix(state) % static_cast<uint64_t>(n));
    for (int r = 0; r < s; ++r)
      if (sample[r] == sample[s]) return false;
  }
  return true;
}

// Rigid motions preserve distances: matching edges of a correct sample have
// (nearly) the same length. Rejects most outlier samples before any fit.
bool edgeLengthsAgree(const Correspondences& c, const int sample[3], double ratio) {
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3;
    const double ls = (c[sample[a]].source - c[sample[b]].source).norm();
    const double lt = (c[sample[a]].target - c[sample[b]].target).norm();
    if (ls < ratio * lt || lt < ratio * ls) return false;
  }
  return true;
}

struct Support {
  int count = 0;       // correspondence inliers (they set the adaptive stop)
  double score = 0.0;  // what ranks models: inliers, plane matches counting plane_vote
};

bool better(const Support& a, long a_iteration, const Support& b, long b_iteration) {
  if (a.score != b.score) return a.score > b.score;
  if (a.score <= 0.0) return false;
  return a_iteration < b_iteration;  // the same winner whatever the thread count
}

Support support(const Correspondences& c, const Eigen::Matrix4d& T, float threshold_sq, double plane_vote) {
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
  Support s;
  for (const auto& m : c) {
    if (!((R * m.source + t - m.target).squaredNorm() < threshold_sq)) continue;
    ++s.count;
    s.score += m.on_planes ? plane_vote : 1.0;
  }
  return s;
}

}  // namespace

EstimateResult ransac(const Correspondences& correspondences, const RansacOptions& options) {
  EstimateResult result;
  const int n = static_cast<int>(correspondences.size());
  if (n < 3) return result;
  const float threshold_sq = static_cast<float>(options.inlier_threshold * options.inlier_threshold);
  const int batch = 256;

  Support best_support;
  long best_iteration = -1;
  Eigen::Matrix4d best = Eigen::Matrix4d::Identity();
  long required = options.max_iterations;
  long done = 0;
  while (done < required) {
    const long end = std::min<long>(done + batch, required);
#pragma omp parallel for num_threads(options.threads) schedule(dynamic, 16)
    for (long it = done; it < end; ++it) {
      int sample[3];
      if (!drawSample(options.seed * 0x100000001B3ULL + static_cast<uint64_t>(it), n, sample)) continue;
      if (!edgeLengthsAgree(correspondences, sample, options.edge_length_ratio)) continue;
      const auto T = weightedSvd(correspondences, {sample[0], sample[1], sample[2]});
      if (!T) continue;
      const Support s = support(correspondences, *T, threshold_sq, options.plane_vote);
#pragma omp critical(cmhanet_ransac_best)
      if (s.count > 0 && better(s, it, best_support, best_iteration)) {
        best_support = s;
        best_iteration = it;
        best = *T;
      }
    }
    done = end;
    // Standard adaptive stop: enough iterations to draw one all-inlier sample
    // with the requested confidence at the best model's inlier ratio.
    const int best_count = best_support.count;
    const double w = static_cast<double>(best_count) / n;
    if (w > 0.0) {
      const double p_good = std::pow(w, 3);
      const double needed = p_good >= 1.0 ? 1.0 : std::log(1.0 - options.confidence) / std::log(1.0 - p_good);
      required = std::min<long>(options.max_iterations, static_cast<long>(std::ceil(needed)));
    }
  }
  result.iterations = static_cast<int>(done);
  if (best_support.count < 3) return result;

  // Refit on the consensus set until it stops growing.
  result.T_target_source = best;
  result.inliers = inlierIndices(correspondences, best, options.inlier_threshold);
  for (int step = 0; step < 5; ++step) {
    const auto refit = weightedSvd(correspondences, result.inliers);
    if (!refit) break;
    auto inliers = inlierIndices(correspondences, *refit, options.inlier_threshold);
    if (inliers.size() < result.inliers.size()) break;
    const bool same = inliers == result.inliers;
    result.T_target_source = *refit;
    result.inliers = std::move(inliers);
    if (same) break;
  }
  result.valid = true;
  return result;
}

}  // namespace cmhanet
