#include "cmhanet/features/fpfh.hpp"

#include <pcl/features/fpfh_omp.h>
#include <pcl/search/kdtree.h>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/kdtree.hpp"
#include "pcl_bridge.hpp"

namespace cmhanet {

Descriptors computeFpfh(const PointCloud& cloud, float radius, int threads) {
  if (cloud.empty()) throw InputError("points", "cloud is empty");
  if (!cloud.hasNormals()) throw InputError("normals", "FPFH needs one normal per point");
  auto points = detail::toPclPoints(cloud.points);
  auto normals = detail::toPclNormals(cloud.normals);
  pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> estimator(threads);
  estimator.setInputCloud(points);
  estimator.setInputNormals(normals);
  estimator.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  estimator.setRadiusSearch(radius);
  pcl::PointCloud<pcl::FPFHSignature33> features;
  estimator.compute(features);

  Descriptors out(cloud.size(), 33);
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    for (int b = 0; b < 33; ++b) {
      const float value = features[i].histogram[b];
      out(i, b) = std::isfinite(value) ? value : 0.f;
    }
  }
  return out;
}

Correspondences matchDescriptors(const PointCloud& source, const Descriptors& source_desc, const PointCloud& target,
                                 const Descriptors& target_desc, bool mutual, int min_mutual) {
  if (source_desc.rows() != source.size() || target_desc.rows() != target.size())
    throw InputError("descriptors", "need one descriptor row per point");
  if (source_desc.cols() != target_desc.cols())
    throw InputError("descriptors", "source and target descriptors differ in width");
  if (source.empty() || target.empty()) return {};

  const FeatureKdTree target_tree(target_desc);
  std::vector<int> forward(source.size());
  float d2 = 0;
  for (Eigen::Index i = 0; i < source.size(); ++i) forward[i] = target_tree.nearest(source_desc.row(i).data(), d2);

  std::vector<int> backward;
  if (mutual) {
    const FeatureKdTree source_tree(source_desc);
    backward.resize(target.size());
    for (Eigen::Index j = 0; j < target.size(); ++j) backward[j] = source_tree.nearest(target_desc.row(j).data(), d2);
  }

  auto make = [&](int i, int j) {
    Correspondence c;
    c.source = source.points.row(i).transpose();
    c.target = target.points.row(j).transpose();
    c.source_index = i;
    c.target_index = j;
    return c;
  };
  Correspondences matches;
  if (mutual) {
    for (Eigen::Index i = 0; i < source.size(); ++i)
      if (backward[forward[i]] == i) matches.push_back(make(static_cast<int>(i), forward[i]));
    if (static_cast<int>(matches.size()) >= min_mutual) return matches;
    matches.clear();
  }
  for (Eigen::Index i = 0; i < source.size(); ++i) matches.push_back(make(static_cast<int>(i), forward[i]));
  return matches;
}

}  // namespace cmhanet
