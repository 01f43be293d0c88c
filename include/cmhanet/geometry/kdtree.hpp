#pragma once
// Thin wrapper over nanoflann for row-major float matrices of any width: 3-D
// points for geometry, 33-D FPFH (or learned) descriptors for matching.
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <vector>

namespace cmhanet {

template <int Dim>
class KdTree {
 public:
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Dim, Eigen::RowMajor>;

  /// Keeps a reference to `data`: it must outlive the tree.
  explicit KdTree(const Matrix& data)
      : data_(data), index_(std::make_unique<Index>(data.cols(), std::cref(data_), 16)) {
    index_->index->buildIndex();
  }

  /// Nearest `k` rows (fewer when the set is small), closest first.
  void knn(const float* query, int k, std::vector<int>& indices, std::vector<float>& sq_dists) const {
    const auto n = std::min<Eigen::Index>(k, data_.rows());
    std::vector<Eigen::Index> idx(n);
    sq_dists.resize(n);
    nanoflann::KNNResultSet<float, Eigen::Index> result(n);
    result.init(idx.data(), sq_dists.data());
    index_->index->findNeighbors(result, query, nanoflann::SearchParams());
    indices.assign(idx.begin(), idx.begin() + result.size());
    sq_dists.resize(result.size());
  }

  /// Nearest row and its squared distance.
  int nearest(const float* query, float& sq_dist) const {
    Eigen::Index idx = -1;
    nanoflann::KNNResultSet<float, Eigen::Index> result(1);
    result.init(&idx, &sq_dist);
    index_->index->findNeighbors(result, query, nanoflann::SearchParams());
    return static_cast<int>(idx);
  }

  /// Nearest row within squared distance `max_sq_dist` (inclusive) and its squared
  /// distance, or -1 when there is none. The same row `nearest` finds whenever
  /// that one is within reach (the same traversal, ties alike), but the search
  /// starts with the bound instead of infinity, so it skips every branch beyond
  /// it: a query with nothing near (the part of a frame the other does not see)
  /// costs a few leaves instead of a walk to the closest point wherever it is.
  int nearestWithin(const float* query, float max_sq_dist, float& sq_dist) const {
    Eigen::Index idx = -1;
    nanoflann::KNNResultSet<float, Eigen::Index> result(1);
    result.init(&idx, &sq_dist);
    // Leaves keep a point only when it is strictly below the worst distance.
    sq_dist = std::nextafter(max_sq_dist, std::numeric_limits<float>::infinity());
    index_->index->findNeighbors(result, query, nanoflann::SearchParams());
    return result.size() > 0 ? static_cast<int>(idx) : -1;
  }
  /// All rows within `radius`, closest first.
  void radius(const float* query, float radius, std::vector<int>& indices) const {
    std::vector<std::pair<Eigen::Index, float>> found;
    index_->index->radiusSearch(query, radius * radius, found, nanoflann::SearchParams(32, 0.f, true));
    indices.resize(found.size());
    for (size_t i = 0; i < found.size(); ++i) indices[i] = static_cast<int>(found[i].first);
  }

  Eigen::Index size() const { return data_.rows(); }

 private:
  using Index = nanoflann::KDTreeEigenMatrixAdaptor<Matrix, Dim, nanoflann::metric_L2_Simple, true>;
  const Matrix& data_;
  std::unique_ptr<Index> index_;
};

using PointKdTree = KdTree<3>;
using FeatureKdTree = KdTree<Eigen::Dynamic>;

}  // namespace cmhanet
