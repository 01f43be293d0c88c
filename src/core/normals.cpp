#include "cmhanet/geometry/normals.hpp"

#include <pcl/features/normal_3d_omp.h>
#include <pcl/search/kdtree.h>

#include "cmhanet/core/errors.hpp"
#include "pcl_bridge.hpp"

namespace cmhanet {

Points estimateNormals(const Points& points, float radius, const Eigen::Vector3f& viewpoint, int threads) {
  if (points.rows() == 0) throw InputError("points", "cloud is empty");
  if (!(radius > 0.f)) throw InputError("normal_radius", "must be > 0");
  auto cloud = detail::toPclPoints(points);
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimator(threads);
  estimator.setInputCloud(cloud);
  estimator.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  estimator.setRadiusSearch(radius);
  estimator.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  pcl::PointCloud<pcl::Normal> normals;
  estimator.compute(normals);

  Points out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    Eigen::Vector3f n = normals[i].getNormalVector3fMap();
    if (!n.allFinite()) {
      // Isolated point: the best guess for a depth sample is the viewing ray.
      n = (viewpoint - points.row(i).transpose()).normalized();
      if (!n.allFinite()) n = Eigen::Vector3f::UnitZ();
    }
    out.row(i) = n.transpose();
  }
  return out;
}

}  // namespace cmhanet
