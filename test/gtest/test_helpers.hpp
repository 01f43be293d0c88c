#pragma once
// Shared fixtures: the shipped 7-Scenes frames and small geometric helpers.
#include <Eigen/Geometry>
#include <random>
#include <string>

#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "cmhanet/io/datasets.hpp"

namespace cmhanet::test {

inline std::string dataDir() { return CMHANET_TEST_DATA; }

/// Frame `number` of a folder in the 7-Scenes layout.
inline RgbdFrame frameIn(const std::string& folder, int number) {
  SevenScenesDataset dataset(folder);
  return dataset.load(dataset.indexOf(number));
}

inline RgbdFrame shippedFrame(int number) { return frameIn(dataDir(), number); }

/// A shipped TUM fr1/rpy frame (test/data/tum-fr1-rpy: frames 60 and 165, which share no surface).
inline RgbdFrame shippedTumFrame(int number) { return frameIn(dataDir() + "/tum-fr1-rpy", number); }

/// Real points of a shipped frame on a voxel grid.
inline Points shippedPoints(int number, float voxel) {
  return gridSubsample(depthToPoints(shippedFrame(number)).points, voxel);
}

inline Eigen::Matrix4d makeTransform(double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

}  // namespace cmhanet::test
