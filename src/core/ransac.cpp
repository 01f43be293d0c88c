#include <algorithm>
#include <cmath>

#include "cmhanet/estimators.hpp"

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
  double score = 0.0;  // what ranks models: inliers, plane matches counting plane_vote; or geometric fitness
  double error = 0.0;  // geometric score: summed squared distances of the fitting points (breaks ties)
};

bool better(const Support& a, long a_iteration, const Support& b, long b_iteration) {
  if (a.score != b.score) return a.score > b.score;
  if (a.score <= 0.0) return false;
  if (a.error != b.error) return a.error < b.error;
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

// Open3D's fitness: source grid points the model lays within the threshold of a
// target grid point (the score), and their summed squared distances. Stops early,
// returning false, once the score can no longer reach `bound`: such a model cannot
// win, so the answer is the same and most models cost a fraction of the grid.
bool scoreGeometry(const RansacGeometry& geometry, const Eigen::Matrix4d& T, float threshold_sq, double bound,
                   double free_space_penalty, Support& s) {
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
  const Eigen::Index n = geometry.source.rows();
  s.score = 0.0;
  s.error = 0.0;
  float d2 = 0.f;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (s.score + static_cast<double>(n - i) < bound) return false;
    const Eigen::Vector3f p = R * geometry.source.row(i).transpose() + t;
    // Within reach and strictly closer than the threshold, as with an unbounded search.
    if (geometry.target.nearestWithin(p.data(), threshold_sq, d2) >= 0 && d2 < threshold_sq) {
      s.score += 1.0;
      s.error += d2;
    } else if (geometry.target_seen && free_space_penalty > 0.0 &&
               geometry.target_seen->judge(p) == FreeSpaceGrid::Verdict::InFront) {
      s.score -= free_space_penalty;
    }
  }
  return true;
}

// Open3D's CorrespondenceCheckerBasedOnDistance: the sample's own matches must fit its model.
bool sampleFits(const Correspondences& c, const int sample[3], const Eigen::Matrix4d& T, float threshold_sq) {
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
  for (int k = 0; k < 3; ++k)
    if (!((R * c[sample[k]].source + t - c[sample[k]].target).squaredNorm() < threshold_sq)) return false;
  return true;
}

}  // namespace

EstimateResult ransac(const Correspondences& correspondences, const RansacOptions& options,
                      const RansacGeometry* geometry) {
  EstimateResult result;
  const int n = static_cast<int>(correspondences.size());
  if (n < 3) return result;
  const float threshold_sq = static_cast<float>(options.inlier_threshold * options.inlier_threshold);
  const bool geometric = options.geometric_score && geometry && geometry->source.rows() > 0;
  const int batch = 256;

  Support best_support;
  long best_iteration = -1;
  Eigen::Matrix4d best = Eigen::Matrix4d::Identity();
  long required = options.max_iterations;
  long done = 0;
  while (done < required) {
    const long end = std::min<long>(done + batch, required);
    // Read once per batch, so that which models are cut short does not depend on
    // the threads' timing (a model below the batch's start cannot win).
    const double bound = best_support.score;
#pragma omp parallel for num_threads(options.threads) schedule(dynamic, 16)
    for (long it = done; it < end; ++it) {
      int sample[3];
      if (!drawSample(options.seed * 0x100000001B3ULL + static_cast<uint64_t>(it), n, sample)) continue;
      if (!edgeLengthsAgree(correspondences, sample, options.edge_length_ratio)) continue;
      const auto T = weightedSvd(correspondences, {sample[0], sample[1], sample[2]});
      if (!T) continue;
      if (geometric && !sampleFits(correspondences, sample, *T, threshold_sq)) continue;
      Support s = support(correspondences, *T, threshold_sq, options.plane_vote);
      if (geometric && !scoreGeometry(*geometry, *T, threshold_sq, bound, options.free_space_penalty, s)) continue;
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
