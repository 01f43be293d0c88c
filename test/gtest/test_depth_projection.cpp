#include <gtest/gtest.h>

#include <cmath>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

namespace {

RgbdFrame syntheticFrame(int width, int height, float depth_m) {
  RgbdFrame f;
  f.depth = cv::Mat(height, width, CV_32FC1, cv::Scalar(depth_m));
  f.depth_intrinsics = {585, 585, 320, 240, width, height};
  return f;
}

// Expects InputError whose field is `field`.
template <typename F>
void expectInputError(F&& f, const std::string& field) {
  try {
    f();
    FAIL() << "expected InputError on " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos);
  }
}

}  // namespace

TEST(DepthProjection, BackProjectsHandCheckedPixel) {
  // frame-000100, pixel (u=400, v=300) reads 2187 mm. With fx=fy=585,
  // cx=320, cy=240: x = 80*2.187/585 = 0.299077, y = 60*2.187/585 = 0.224308.
  RgbdFrame frame = test::shippedFrame(100);
  ASSERT_EQ(frame.depth.at<uint16_t>(300, 400), 2187);
  cv::Mat only(frame.depth.size(), CV_16UC1, cv::Scalar(0));
  only.at<uint16_t>(300, 400) = 2187;
  frame.depth = only;
  const PointCloud cloud = depthToPoints(frame);
  ASSERT_EQ(cloud.size(), 1);
  EXPECT_NEAR(cloud.points(0, 0), 0.299077, 1e-5);
  EXPECT_NEAR(cloud.points(0, 1), 0.224308, 1e-5);
  EXPECT_NEAR(cloud.points(0, 2), 2.187, 1e-6);
  // Colour of the same pixel, RGB order.
  const cv::Vec3b rgb = frame.color.at<cv::Vec3b>(300, 400);
  EXPECT_NEAR(cloud.colors(0, 0), rgb[0] / 255.0, 1e-6);
  EXPECT_NEAR(cloud.colors(0, 2), rgb[2] / 255.0, 1e-6);
}

TEST(DepthProjection, DropsInvalidAndOutOfRangeDepth) {
  RgbdFrame frame = test::shippedFrame(100);
  const int zeros = frame.depth.total() - cv::countNonZero(frame.depth);
  const PointCloud all = depthToPoints(frame, {0.0f, 10.0f, 1});
  EXPECT_EQ(all.size(), static_cast<Eigen::Index>(frame.depth.total()) - zeros);
  const PointCloud near = depthToPoints(frame, {0.1f, 2.0f, 1});
  EXPECT_LT(near.size(), all.size());
  EXPECT_LE(near.points.col(2).maxCoeff(), 2.0f);
  EXPECT_GE(near.points.col(2).minCoeff(), 0.1f);
}

TEST(DepthProjection, MetreDepthWithNaNHoles) {
  RgbdFrame frame = syntheticFrame(64, 48, 1.5f);
  frame.depth_intrinsics = {50, 50, 32, 24, 64, 48};
  frame.depth.at<float>(0, 0) = std::nanf("");
  frame.depth.at<float>(1, 1) = 0.0f;
  const PointCloud cloud = depthToPoints(frame);
  EXPECT_EQ(cloud.size(), 64 * 48 - 2);
  EXPECT_TRUE(cloud.points.allFinite());
}

TEST(DepthProjection, ColourThroughExtrinsicWhenNotRegistered) {
  // Colour camera 0.2 m to the left of depth (T_color_depth translates +x):
  // a point at 1 m lands 585 * 0.2 / 1 = 117 px to the right in colour.
  RgbdFrame frame = syntheticFrame(640, 480, 1.0f);
  frame.depth_registered_to_color = false;
  frame.color_intrinsics = frame.depth_intrinsics;
  frame.T_color_depth.translation() = Eigen::Vector3d(0.2, 0, 0);
  frame.color = cv::Mat(480, 640, CV_8UC3);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) frame.color.at<cv::Vec3b>(v, u) = cv::Vec3b(u % 256, 0, 0);
  frame.depth = cv::Mat(480, 640, CV_32FC1, cv::Scalar(0.f));
  frame.depth.at<float>(100, 200) = 1.0f;  // -> colour column 317
  frame.depth.at<float>(100, 600) = 1.0f;  // -> column 717: outside the image, black
  const PointCloud cloud = depthToPoints(frame);
  ASSERT_EQ(cloud.size(), 2);
  EXPECT_NEAR(cloud.colors(0, 0), 317 % 256 / 255.0, 1e-6);
  EXPECT_EQ(cloud.colors(1, 0), 0.0f);
}

TEST(DepthProjection, BadInputNamesTheField) {
  expectInputError([] { depthToPoints(RgbdFrame{}); }, "depth");
  expectInputError(
      [] {
        RgbdFrame f = syntheticFrame(64, 48, std::nanf(""));
        f.depth_intrinsics = {50, 50, 32, 24, 64, 48};
        depthToPoints(f);
      },
      "depth");
  expectInputError(
      [] {
        RgbdFrame f = syntheticFrame(64, 48, 1.f);
        f.depth_intrinsics.width = 640;  // camera_info for another resolution
        depthToPoints(f);
      },
      "depth_intrinsics");
  expectInputError(
      [] {
        RgbdFrame f = syntheticFrame(64, 48, 1.f);
        f.depth_intrinsics.fx = 0;
        depthToPoints(f);
      },
      "depth_intrinsics.fx");
  expectInputError(
      [] {
        RgbdFrame f = syntheticFrame(64, 48, 1.f);
        f.depth = cv::Mat(48, 64, CV_8UC1, cv::Scalar(1));
        depthToPoints(f);
      },
      "depth.encoding");
  expectInputError(
      [] {
        RgbdFrame f = syntheticFrame(64, 48, 1.f);
        f.color = cv::Mat(24, 32, CV_8UC3);
        depthToPoints(f);
      },
      "color");
  expectInputError(
      [] {
        RgbdFrame f = syntheticFrame(64, 48, 1.f);
        f.color = cv::Mat(48, 64, CV_8UC1);
        depthToPoints(f);
      },
      "color.encoding");
}
