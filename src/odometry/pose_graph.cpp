#include "cmhanet/odometry/pose_graph.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <set>

#include "cmhanet/core/stopwatch.hpp"

namespace cmhanet::odometry {

namespace {

Eigen::Matrix<double, 6, 6> whitening(const Covariance6& covariance) {
  // U with U^T U = covariance^-1: residual U xi has identity covariance.
  const Covariance6 information = covariance.inverse();
  return Eigen::LLT<Covariance6>(0.5 * (information + information.transpose())).matrixU();
}

/// The left perturbation xi (in `from`, ROS order) that takes the estimated step
/// to the measured one: exp(xi) = Z (T_from^-1 T_to)^-1.
template <typename T>
Eigen::Matrix<T, 6, 1> stepError(const Eigen::Quaternion<T>& q_from, const Eigen::Matrix<T, 3, 1>& p_from,
                                 const Eigen::Quaternion<T>& q_to, const Eigen::Matrix<T, 3, 1>& p_to,
                                 const Eigen::Quaterniond& q_z, const Eigen::Vector3d& p_z) {
  const Eigen::Quaternion<T> q_est = q_from.conjugate() * q_to;
  const Eigen::Matrix<T, 3, 1> p_est = q_from.conjugate() * (p_to - p_from);
  const Eigen::Quaternion<T> q_error = q_z.template cast<T>() * q_est.conjugate();
  Eigen::Matrix<T, 6, 1> xi;
  xi.template head<3>() = p_z.template cast<T>() - q_error * p_est;
  // 2 vec(q) is the rotation vector to first order; the sign picks the short way.
  xi.template tail<3>() = (q_error.w() < T(0) ? T(-2.0) : T(2.0)) * q_error.vec();
  return xi;
}

struct StepResidual {
  StepResidual(const Eigen::Matrix4d& T_from_to, const Covariance6& covariance)
      : q_z(Eigen::Matrix3d(T_from_to.topLeftCorner<3, 3>())),
        p_z(T_from_to.topRightCorner<3, 1>()),
        sqrt_information(whitening(covariance)) {}

  template <typename T>
  bool operator()(const T* q_from, const T* p_from, const T* q_to, const T* p_to, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> qa(q_from), qb(q_to);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> pa(p_from), pb(p_to);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_information.template cast<T>() * stepError<T>(qa, pa, qb, pb, q_z, p_z);
    return true;
  }

  Eigen::Quaterniond q_z;
  Eigen::Vector3d p_z;
  Eigen::Matrix<double, 6, 6> sqrt_information;
};

Eigen::Matrix4d relative(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) { return a.inverse() * b; }

}  // namespace

void PoseGraph::addKeyframe(int id, const Eigen::Matrix4d& T_map_keyframe, bool fixed) {
  if (fixed || fixed_.empty()) fixed_.insert(id);
  poses_[id] = T_map_keyframe;
}

void PoseGraph::addStep(int from, int to, const Eigen::Matrix4d& T_from_to, const Covariance6& covariance) {
  if (!hasKeyframe(from) || !hasKeyframe(to)) return;
  edges_.push_back({from, to, T_from_to, covariance, false});
}

double PoseGraph::chi2(const PoseGraphEdge& edge) const {
  const Eigen::Matrix4d estimate = relative(poses_.at(edge.from), poses_.at(edge.to));
  const Eigen::Quaterniond qa = Eigen::Quaterniond::Identity(), qb(Eigen::Matrix3d(estimate.topLeftCorner<3, 3>()));
  const Eigen::Vector3d pa = Eigen::Vector3d::Zero(), pb = estimate.topRightCorner<3, 1>();
  const Eigen::Quaterniond q_z(Eigen::Matrix3d(edge.T_from_to.topLeftCorner<3, 3>()));
  const Eigen::Matrix<double, 6, 1> r =
      whitening(edge.covariance) * stepError<double>(qa, pa, qb, pb, q_z, edge.T_from_to.topRightCorner<3, 1>());
  return r.squaredNorm();
}

std::optional<Covariance6> PoseGraph::chainCovariance(int from, int to) const {
  // Each keyframe has at most one step into it (from the keyframe it was tracked
  // or relocalised from): the chain is a forest whose roots are the fixed
  // keyframes. The two branches from a common ancestor, or from two fixed roots
  // (where each is relative to the other is known exactly), are independent.
  std::map<int, const PoseGraphEdge*> into;
  for (const auto& e : edges_)
    if (!e.loop) into.emplace(e.to, &e);
  const auto ancestors = [&](int id) {
    std::vector<int> path{id};
    std::set<int> seen{id};
    for (auto it = into.find(id); it != into.end() && seen.insert(it->second->from).second;
         it = into.find(it->second->from))
      path.push_back(it->second->from);
    return path;
  };
  const std::vector<int> up_from = ancestors(from), up_to = ancestors(to);
  const std::set<int> from_set(up_from.begin(), up_from.end());
  const auto common = std::find_if(up_to.begin(), up_to.end(), [&](int id) { return from_set.count(id) > 0; });
  int root_from = up_from.back(), root_to = up_to.back();
  if (common != up_to.end())
    root_from = root_to = *common;
  else if (!fixed_.count(root_from) || !fixed_.count(root_to))
    return std::nullopt;
  // Covariance of T_root_id (in root) along the path down to id.
  const auto down = [&](const std::vector<int>& path, int root) {
    Covariance6 cov = Covariance6::Zero();
    for (auto it = std::find(path.rbegin(), path.rend(), root); it + 1 != path.rend(); ++it) {
      const PoseGraphEdge* step = into.at(*(it + 1));
      cov = composeCovariance(relative(poses_.at(root), poses_.at(step->from)), cov, step->covariance);
    }
    return cov;
  };
  const Covariance6 Ad_roots = adjoint(relative(poses_.at(root_from), poses_.at(root_to)));
  const Covariance6 Ad = adjoint(relative(poses_.at(from), poses_.at(root_from)));
  return Ad * (down(up_from, root_from) + Ad_roots * down(up_to, root_to) * Ad_roots.transpose()) * Ad.transpose();
}

bool PoseGraph::addLoopClosure(int from, int to, const Eigen::Matrix4d& T_from_to, const Covariance6& covariance,
                               double* chi2_out) {
  if (!hasKeyframe(from) || !hasKeyframe(to) || from == to) return false;
  const auto chain = chainCovariance(from, to);
  if (!chain) return false;
  PoseGraphEdge closure{from, to, T_from_to, covariance + *chain, true};
  const double distance = chi2(closure);
  if (chi2_out) *chi2_out = distance;
  if (!(distance <= options_.max_closure_chi2)) return false;
  closure.covariance = covariance;
  edges_.push_back(closure);
  return true;
}

size_t PoseGraph::loopClosures() const {
  return std::count_if(edges_.begin(), edges_.end(), [](const PoseGraphEdge& e) { return e.loop; });
}

PoseGraphSolve PoseGraph::optimise() {
  PoseGraphSolve solve;
  const auto start = Clock::now();
  while (true) {
    std::map<int, std::array<double, 7>> blocks;  // quaternion x y z w, then position
    for (const auto& [id, T] : poses_) {
      const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
      blocks[id] = {q.x(), q.y(), q.z(), q.w(), T(0, 3), T(1, 3), T(2, 3)};
    }
    ceres::Problem problem;
    for (const auto& e : edges_) {
      auto* cost =
          new ceres::AutoDiffCostFunction<StepResidual, 6, 4, 3, 4, 3>(new StepResidual(e.T_from_to, e.covariance));
      // Cauchy at the rejection distance: a closure the rest disagrees with pulls
      // the graph less, the further off it is, until the check below drops it.
      ceres::LossFunction* loss = e.loop ? new ceres::CauchyLoss(std::sqrt(options_.max_closure_chi2)) : nullptr;
      double* a = blocks[e.from].data();
      double* b = blocks[e.to].data();
      problem.AddResidualBlock(cost, loss, a, a + 4, b, b + 4);
    }
    for (auto& [id, block] : blocks)
      if (problem.HasParameterBlock(block.data())) {
        problem.SetManifold(block.data(), new ceres::EigenQuaternionManifold);
        if (fixed_.count(id)) {
          problem.SetParameterBlockConstant(block.data());
          problem.SetParameterBlockConstant(block.data() + 4);
        }
      }
    if (problem.NumResidualBlocks() == 0) break;
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    options.max_num_iterations = options_.max_iterations;
    options.num_threads = 1;  // the tracker keeps the other core
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    solve.solved = summary.IsSolutionUsable();
    solve.iterations += static_cast<int>(summary.iterations.size());
    if (solve.initial_cost == 0.0) solve.initial_cost = summary.initial_cost;
    solve.final_cost = summary.final_cost;
    if (!solve.solved) break;
    for (auto& [id, block] : blocks) {
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      T.topLeftCorner<3, 3>() = Eigen::Quaterniond(block[3], block[0], block[1], block[2]).normalized().matrix();
      T.topRightCorner<3, 1>() << block[4], block[5], block[6];
      poses_[id] = T;
    }
    // The worst closure the solved graph disagrees with goes, then the graph is solved again.
    auto worst = edges_.end();
    double worst_chi2 = options_.max_closure_chi2;
    for (auto it = edges_.begin(); it != edges_.end(); ++it)
      if (it->loop)
        if (const double distance = chi2(*it); distance > worst_chi2) worst_chi2 = distance, worst = it;
    if (worst == edges_.end()) break;
    edges_.erase(worst);
    ++solve.rejected;
  }
  solve.seconds = secondsSince(start);
  return solve;
}

std::optional<Eigen::Matrix4d> PoseGraph::pose(int id) const {
  const auto it = poses_.find(id);
  if (it == poses_.end()) return std::nullopt;
  return it->second;
}

void PoseGraph::clear() {
  poses_.clear();
  edges_.clear();
  fixed_.clear();
}

}  // namespace cmhanet::odometry
