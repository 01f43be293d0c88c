#pragma once
// Internal: copies between the core's Eigen clouds and PCL clouds, for the
// stages where PCL does the work (normals, FPFH).
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cmhanet/geometry/point_cloud.hpp"

namespace cmhanet::detail {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr toPclPoints(const Points& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) (*cloud)[i].getVector3fMap() = points.row(i).transpose();
  return cloud;
}

inline pcl::PointCloud<pcl::Normal>::Ptr toPclNormals(const Points& normals) {
  pcl::PointCloud<pcl::Normal>::Ptr cloud(new pcl::PointCloud<pcl::Normal>);
  cloud->resize(normals.rows());
  for (Eigen::Index i = 0; i < normals.rows(); ++i) (*cloud)[i].getNormalVector3fMap() = normals.row(i).transpose();
  return cloud;
}

}  // namespace cmhanet::detail
