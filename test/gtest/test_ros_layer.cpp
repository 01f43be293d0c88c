#include <cv_bridge/cv_bridge.h>
#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet_ros/compressed_image.hpp"
#include "cmhanet_ros/frame_conversion.hpp"
#include "cmhanet_ros/input_monitor.hpp"
#include "cmhanet_ros/ros_output.hpp"
#include "cmhanet_ros/stamp_policy.hpp"
#include "test_helpers.hpp"

using namespace cmhanet_ros;

namespace {

sensor_msgs::Image imageMsg(const cv::Mat& m, const std::string& encoding) {
  sensor_msgs::Image msg;
  msg.width = m.cols;
  msg.height = m.rows;
  msg.encoding = encoding;
  msg.step = static_cast<uint32_t>(m.step);
  msg.data.assign(m.datastart, m.dataend);
  msg.header.frame_id = "cam";
  return msg;
}

sensor_msgs::CameraInfo infoMsg(double fx, int width = 640, int height = 480) {
  sensor_msgs::CameraInfo info;
  info.width = width;
  info.height = height;
  info.K = {fx, 0, 320, 0, fx, 240, 0, 0, 1};
  return info;
}

struct Msgs {
  sensor_msgs::Image rgb, depth;
};

Msgs shippedMsgs() {
  const cmhanet::RgbdFrame f = cmhanet::test::shippedFrame(100);
  return {imageMsg(f.color, "rgb8"), imageMsg(f.depth, "16UC1")};
}

template <typename F>
std::string errorField(F&& f) {
  try {
    f();
  } catch (const cmhanet::InputError& e) {
    return e.field();
  }
  return "(no error)";
}

}  // namespace

TEST(FrameConversion, ShippedFrameRoundTrips) {
  const Msgs m = shippedMsgs();
  const cmhanet::RgbdFrame f = toRgbdFrame(m.rgb, infoMsg(585), m.depth);
  EXPECT_EQ(f.depth.type(), CV_16UC1);
  EXPECT_EQ(f.depth.at<uint16_t>(300, 400), 2187);
  EXPECT_DOUBLE_EQ(f.depth_intrinsics.fx, 585);
  EXPECT_EQ(f.frame_id, "cam");
  // bgr8 is converted to RGB.
  cv::Mat bgr;
  cv::cvtColor(cmhanet::test::shippedFrame(100).color, bgr, cv::COLOR_RGB2BGR);
  const cmhanet::RgbdFrame g = toRgbdFrame(imageMsg(bgr, "bgr8"), infoMsg(585), m.depth);
  EXPECT_EQ(cv::norm(f.color, g.color, cv::NORM_INF), 0);
}

TEST(FrameConversion, BadInputNamesTopicAndField) {
  const Msgs m = shippedMsgs();
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), imageMsg(cv::Mat(480, 640, CV_8UC3), "rgb8")); }),
            "depth/image.encoding");
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(0), m.depth); }), "rgb/camera_info.K");
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585, 320, 240), m.depth); }), "rgb/camera_info");
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), sensor_msgs::Image{}); }), "depth/image");
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), imageMsg(cv::Mat(240, 320, CV_16UC1), "16UC1")); }),
            "depth/image");
  EXPECT_EQ(errorField([&] { toRgbdFrame(imageMsg(cv::Mat(480, 640, CV_16UC3), "rgb16"), infoMsg(585), m.depth); }),
            "rgb/image.encoding");
}

// A depth camera of half the resolution at the colour camera's centre: every
// depth pixel (u, v) is colour pixel (2u, 2v), so the unregistered frame's
// coloured points must be the registered frame's at stride 2. A frame treated
// as registered would take colour pixel (u, v) instead.
TEST(FrameConversion, UnregisteredDepthIsColouredThroughItsOwnCamera) {
  const Msgs m = shippedMsgs();
  cv::Mat half;
  cv::resize(cmhanet::test::shippedFrame(100).depth, half, cv::Size(320, 240), 0, 0, cv::INTER_NEAREST);
  sensor_msgs::Image depth = imageMsg(half, "16UC1");
  depth.header.frame_id = "cam_depth";
  DepthCamera camera;
  camera.info = infoMsg(292.5, 320, 240);
  camera.info.K[2] = 160;
  camera.info.K[5] = 120;
  const cmhanet::RgbdFrame f = toRgbdFrame(m.rgb, infoMsg(585), depth, &camera);
  EXPECT_FALSE(f.depth_registered_to_color);
  EXPECT_EQ(f.frame_id, "cam_depth");
  EXPECT_DOUBLE_EQ(f.depth_intrinsics.fx, 292.5);
  EXPECT_DOUBLE_EQ(f.color_intrinsics.fx, 585);

  cmhanet::DepthOptions every_other;
  every_other.stride = 2;
  const cmhanet::PointCloud expected = cmhanet::depthToPoints(toRgbdFrame(m.rgb, infoMsg(585), m.depth), every_other);
  const cmhanet::PointCloud got = cmhanet::depthToPoints(f);
  ASSERT_EQ(got.size(), expected.size());
  EXPECT_LT((got.points - expected.points).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((got.colors - expected.colors).cwiseAbs().maxCoeff(), 1e-6);

  // The depth camera_info is checked against the depth image, and named.
  camera.info = infoMsg(292.5);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), depth, &camera); }), "depth/camera_info");
}

TEST(FrameConversion, OrganizedCloudGivesDepth) {
  const Msgs m = shippedMsgs();
  sensor_msgs::PointCloud2 cloud;
  cloud.header.frame_id = "cam";
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  cloud.height = 480;
  cloud.width = 640;
  modifier.resize(640 * 480);
  cloud.height = 480;
  cloud.width = 640;
  cloud.row_step = 640 * cloud.point_step;
  sensor_msgs::PointCloud2Iterator<float> z(cloud, "z");
  for (int i = 0; i < 640 * 480; ++i, ++z) *z = i == 300 * 640 + 400 ? 2.187f : std::nanf("");
  const cmhanet::RgbdFrame f = toRgbdFrame(m.rgb, infoMsg(585), cloud);
  EXPECT_FLOAT_EQ(f.depth.at<float>(300, 400), 2.187f);
  EXPECT_EQ(f.depth.at<float>(0, 0), 0.f);  // NaN -> invalid
  // Layouts that promise more bytes than the message holds are refused before any read.
  sensor_msgs::PointCloud2 bad = cloud;
  bad.data.resize(16);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), bad); }), "cloud.data");
  bad = cloud;
  bad.data.resize(cloud.data.size() / 2);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), bad); }), "cloud.data");
  bad = cloud;
  for (auto& field : bad.fields)
    if (field.name == "z") field.offset = 1u << 30;
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), bad); }), "cloud.fields");
  bad = cloud;
  bad.row_step = 8;
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), bad); }), "cloud.row_step");
  cloud.height = 1;
  cloud.width = 640 * 480;
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), cloud); }), "cloud");
}

TEST(FrameConversion, StepThatWrapsIn32BitsIsRefused) {
  // 64 x 64 with step 2^26 + 128: step x height wraps to 8192 in 32 bits, the data size.
  const Msgs m = shippedMsgs();
  for (const std::string encoding : {"rgb8", "16UC1"}) {
    sensor_msgs::Image image;
    image.width = image.height = 64;
    image.encoding = encoding;
    image.step = (1u << 26) + 128;
    image.data.resize(8192);
    const std::string topic = encoding == "rgb8" ? "rgb/image" : "depth/image";
    const std::string field = errorField([&] {
      if (encoding == "rgb8") {
        sensor_msgs::Image depth = m.depth;
        depth.width = depth.height = 64;
        toRgbdFrame(image, infoMsg(585, 64, 64), depth);
      } else {
        sensor_msgs::Image rgb = m.rgb;
        rgb.width = rgb.height = 64;
        toRgbdFrame(rgb, infoMsg(585, 64, 64), image);
      }
    });
    EXPECT_EQ(field, topic + ".data") << encoding;
  }
  sensor_msgs::Image narrow = m.depth;
  narrow.step = 640;  // 16UC1 needs 1280 bytes a row
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), narrow); }), "depth/image.step");
}

TEST(FrameConversion, NonFiniteIntrinsicsAreNamed) {
  const Msgs m = shippedMsgs();
  sensor_msgs::CameraInfo info = infoMsg(585);
  info.K[0] = std::nan("");
  try {
    toRgbdFrame(m.rgb, info, m.depth);
    FAIL() << "NaN fx accepted";
  } catch (const cmhanet::InputError& e) {
    EXPECT_EQ(e.field(), "rgb/camera_info.K");
    EXPECT_NE(std::string(e.what()).find("K[0] is nan"), std::string::npos) << e.what();
  }
  info = infoMsg(585);
  info.K[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, info, m.depth); }), "rgb/camera_info.K");
}

TEST(FrameConversion, StepThatCvMatRefusesIsNamed) {
  // 2 x width + 1 bytes a row, step x height bytes sent: cv::Mat threw from cv_bridge.
  const Msgs m = shippedMsgs();
  sensor_msgs::Image odd = m.depth;
  odd.step = 2 * odd.width + 1;
  odd.data.resize(static_cast<size_t>(odd.step) * odd.height);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), odd); }), "depth/image.step");
  sensor_msgs::Image metres = m.depth;
  metres.encoding = "32FC1";
  metres.step = 4 * metres.width + 2;
  metres.data.resize(static_cast<size_t>(metres.step) * metres.height);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, infoMsg(585), metres); }), "depth/image.step");
}

TEST(FrameConversion, ImagesTooSmallToTrackAreRefused) {
  const cv::Mat one_rgb(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)), one_depth(1, 1, CV_16UC1, cv::Scalar(1000));
  EXPECT_EQ(
      errorField([&] { toRgbdFrame(imageMsg(one_rgb, "rgb8"), infoMsg(585, 1, 1), imageMsg(one_depth, "16UC1")); }),
      "depth/image");
}

TEST(FrameConversion, ImpossibleFocalLengthsAndDistortionAreNamed) {
  const Msgs m = shippedMsgs();
  sensor_msgs::CameraInfo info = infoMsg(1e-30);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, info, m.depth); }), "rgb/camera_info.K");
  info = infoMsg(1e9);
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, info, m.depth); }), "rgb/camera_info.K");
  info = infoMsg(585);
  info.D = {0.1, std::nan(""), 0, 0, 0};
  EXPECT_EQ(errorField([&] { toRgbdFrame(m.rgb, info, m.depth); }), "rgb/camera_info.D");
}

TEST(InputMonitor, ExplainsWhySyncNeverFires) {
  const std::vector<std::string> topics{"rgb/image", "rgb/camera_info", "depth/image"};
  InputMonitor::Window w;
  EXPECT_NE(InputMonitor::explainNoSync(w, topics, true, 0.02).find("no message on any input"), std::string::npos);
  w.counts = {{"rgb/image", 30}, {"depth/image", 30}};
  const std::string missing = InputMonitor::explainNoSync(w, topics, true, 0.02);
  EXPECT_NE(missing.find("rgb/camera_info receives nothing"), std::string::npos) << missing;
  w.counts["rgb/camera_info"] = 30;
  w.last_stamp = {{"rgb/image", 10.0}, {"rgb/camera_info", 10.0}, {"depth/image", 10.5}};
  EXPECT_NE(InputMonitor::explainNoSync(w, topics, false, 0.02).find("approx_sync:=true"), std::string::npos);
  EXPECT_NE(InputMonitor::explainNoSync(w, topics, true, 0.02).find("0.5 s"), std::string::npos);
  w.synchronised = 1;
  EXPECT_TRUE(InputMonitor::explainNoSync(w, topics, true, 0.02).empty());
}

TEST(RosOutput, TransformRoundTripAndMarkers) {
  const Eigen::Matrix4d T = cmhanet::test::makeTransform(30, {1, 2, 3}, {0.1, -0.2, 0.3});
  EXPECT_TRUE(fromTransformMsg(toTransformMsg(T)).isApprox(T, 1e-9));
  cmhanet::RegistrationResult r;
  r.correspondences.resize(3);
  r.inlier_indices = {0, 2};
  const auto markers = toCorrespondenceMarkers(r, T, Eigen::Matrix4d::Identity(), "odom", ros::Time(1), {0, 0, 1});
  ASSERT_EQ(markers.markers.size(), 2u);
  EXPECT_EQ(markers.markers[0].points.size(), 4u);  // 2 inliers x 2 ends
  EXPECT_EQ(markers.markers[1].points.size(), 2u);
  EXPECT_DOUBLE_EQ(markers.markers[0].points[1].z, 1.0);  // target end shifted by the offset
  const auto array = toCorrespondenceArray(r, std_msgs::Header{}, "cam");
  EXPECT_TRUE(array.correspondences[0].inlier);
  EXPECT_FALSE(array.correspondences[1].inlier);
}

TEST(RosOutput, MarkersAreColouredByWeightRankAndThinned) {
  cmhanet::RegistrationResult r;
  r.correspondences.resize(101);
  for (int k = 0; k < 100; ++k) {
    r.correspondences[k].weight = 0.05f + 0.001f * float((k * 37) % 100);  // shuffled weights
    r.correspondences[k].source = Eigen::Vector3f(float(k), 0, 0);
    r.inlier_indices.push_back(k);
  }
  const auto all = toCorrespondenceMarkers(r, Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Identity(), "odom",
                                           ros::Time(1), {0, 0, 0}, 1000);
  const auto& inliers = all.markers[0];
  ASSERT_EQ(inliers.points.size(), 200u);
  ASSERT_EQ(inliers.colors.size(), inliers.points.size());  // per vertex
  // The weakest match (k = 0, weight 0.05) is drawn first and red, the strongest
  // (weight 0.149: k with k * 37 % 100 = 99, i.e. k = 27) last and green.
  EXPECT_FLOAT_EQ(inliers.points.front().x, 0.f);
  EXPECT_FLOAT_EQ(inliers.points[inliers.points.size() - 2].x, 27.f);  // the last line's source end
  EXPECT_FLOAT_EQ(inliers.colors.front().r, 1.f);
  EXPECT_FLOAT_EQ(inliers.colors.front().g, 0.f);
  EXPECT_FLOAT_EQ(inliers.colors.back().r, 0.f);
  EXPECT_FLOAT_EQ(inliers.colors.back().g, 1.f);
  EXPECT_EQ(all.markers[1].points.size(), 2u);  // the one outlier
  EXPECT_TRUE(all.markers[1].colors.empty());   // one faint colour for all

  const auto thinned = toCorrespondenceMarkers(r, Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Identity(), "odom",
                                               ros::Time(1), {0, 0, 0}, 10);
  ASSERT_EQ(thinned.markers[0].points.size(), 20u);
  EXPECT_FLOAT_EQ(thinned.markers[0].points.front().x, 0.f);  // still the whole range
  EXPECT_FLOAT_EQ(thinned.markers[0].points[18].x, 27.f);
}

TEST(StampPolicy, RefusesZeroRepeatedAndOlderStampsAndRestartsWhenTheClockJumpsBack) {
  using V = StampPolicy::Verdict;
  StampPolicy policy(1.0);
  EXPECT_EQ(policy.check(0.0, 0.0), V::Zero);
  EXPECT_EQ(policy.check(1000.0, 1000.1), V::Accept);
  EXPECT_EQ(policy.check(1000.0, 1000.2), V::Duplicate);
  EXPECT_EQ(policy.check(999.0, 1000.3), V::Older);  // a stamp 1 s back
  EXPECT_EQ(policy.check(1000.1, 1000.4), V::Accept);
  EXPECT_DOUBLE_EQ(policy.lastStamp(), 1000.1);
  EXPECT_EQ(policy.check(1002.6, 1002.7), V::Accept);
  // A looped bag: the clock itself goes back (by more than 1 s), so does the stamp; a new start.
  EXPECT_EQ(policy.check(1000.0, 1000.05), V::Restart);
  EXPECT_EQ(policy.check(1000.033, 1000.08), V::Accept);
  // A frame of the run before the jump handled after it is refused, and the
  // replayed frame behind it is the one restart of this jump.
  EXPECT_EQ(policy.check(1002.6, 1002.7), V::Accept);
  EXPECT_EQ(policy.check(1002.633, 1000.05), V::BeforeRestart);
  EXPECT_EQ(policy.check(1000.066, 1000.1), V::Restart);
  EXPECT_EQ(policy.check(1000.1, 1000.13), V::Accept);
  // Without a clock (now 0 before /clock comes), a much older stamp is still out of order.
  StampPolicy unclocked(1.0);
  EXPECT_EQ(unclocked.check(1002.6, 0.0), V::Accept);
  EXPECT_EQ(unclocked.check(1000.0, 0.0), V::Older);
  // Live, the clock is ahead of every stamp: an old frame stays out of order.
  EXPECT_EQ(policy.check(998.0, 1000.2), V::Older);
  EXPECT_NE(StampPolicy::explain(V::Older, 999.0, 1000.1).find("1.100 s older"), std::string::npos);
  policy.reset();
  EXPECT_EQ(policy.check(5.0, 1000.1), V::Accept);
}

TEST(CompressedImage, DecodesColourAndBothDepthFormatsAndNamesBadInput) {
  const cmhanet::RgbdFrame frame = cmhanet::test::shippedFrame(100);
  sensor_msgs::CompressedImage colour;
  colour.format = "rgb8; jpeg compressed bgr8";
  cv::imencode(".jpg", frame.color, colour.data);
  const sensor_msgs::ImagePtr rgb = decodeCompressedColour(colour, "rgb/image/compressed");
  EXPECT_EQ(rgb->encoding, "bgr8");
  EXPECT_EQ(static_cast<int>(rgb->width), frame.color.cols);

  // 16UC1: the 12-byte header, then a lossless PNG of the millimetres.
  sensor_msgs::CompressedImage depth;
  depth.format = "16UC1; compressedDepth png";
  std::vector<uint8_t> png;
  cv::imencode(".png", frame.depth, png);
  depth.data.assign(12, 0);
  depth.data.insert(depth.data.end(), png.begin(), png.end());
  const sensor_msgs::ImagePtr mm = decodeCompressedDepth(depth, "depth/image/compressedDepth");
  EXPECT_EQ(mm->encoding, "16UC1");
  const cv::Mat back = cv_bridge::toCvShare(mm)->image;
  EXPECT_EQ(cv::norm(back, frame.depth, cv::NORM_INF), 0.0);

  // 32FC1: inverse depth q = a / d + b, 0 = no depth.
  const float a = 1000.f, b = 10.f;
  cv::Mat q(2, 2, CV_16UC1, cv::Scalar(0));
  q.at<uint16_t>(0, 1) = static_cast<uint16_t>(a / 2.0f + b);  // 2 m
  cv::imencode(".png", q, png);
  depth.format = "32FC1; compressedDepth png";
  depth.data.assign(12, 0);
  std::memcpy(depth.data.data() + 4, &a, 4);
  std::memcpy(depth.data.data() + 8, &b, 4);
  depth.data.insert(depth.data.end(), png.begin(), png.end());
  const sensor_msgs::ImagePtr m = decodeCompressedDepth(depth, "d");
  const cv::Mat metres = cv_bridge::toCvShare(m)->image;
  EXPECT_NEAR(metres.at<float>(0, 1), 2.0f, 1e-4);
  EXPECT_TRUE(std::isnan(metres.at<float>(0, 0)));

  depth.format = "16UC1; compressedDepth rvl";
  EXPECT_THROW(decodeCompressedDepth(depth, "d"), cmhanet::InputError);
  depth.format = "16UC1; compressedDepth png";
  depth.data.resize(8);
  EXPECT_THROW(decodeCompressedDepth(depth, "d"), cmhanet::InputError);
  colour.data.assign(100, 7);
  try {
    decodeCompressedColour(colour, "rgb/image/compressed");
    FAIL() << "garbage decoded";
  } catch (const cmhanet::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rgb/image/compressed"), std::string::npos) << e.what();
  }
}

TEST(CompressedImage, LyingHeadersTruncationAndCorruptQuantisationAreRefusedBeforeDecoding) {
  const cmhanet::RgbdFrame frame = cmhanet::test::shippedFrame(100);
  // A PNG whose IHDR claims 60000 x 60000 (OpenCV threw from imdecode and the manager died).
  std::vector<uint8_t> png;
  cv::imencode(".png", cv::Mat(8, 8, CV_16UC1, cv::Scalar(1000)), png);
  for (int k = 0; k < 2; ++k) {
    const uint32_t side = 60000;
    for (int b = 0; b < 4; ++b) png[16 + 4 * k + b] = static_cast<uint8_t>(side >> (8 * (3 - b)));
  }
  sensor_msgs::CompressedImage depth;
  depth.format = "16UC1; compressedDepth png";
  depth.data.assign(12, 0);
  depth.data.insert(depth.data.end(), png.begin(), png.end());
  EXPECT_EQ(errorField([&] { decodeCompressedDepth(depth, "depth/image/compressedDepth"); }),
            "depth/image/compressedDepth.data");
  sensor_msgs::CompressedImage colour;
  colour.format = "rgb8; png compressed bgr8";
  colour.data.assign(png.begin(), png.end());
  EXPECT_EQ(errorField([&] { decodeCompressedColour(colour, "rgb/image/compressed"); }), "rgb/image/compressed.data");

  // The camera's size is known: another size is refused before it is decoded.
  cmhanet::DecodeLimits camera;
  camera.expected_size = std::make_pair(320u, 240u);
  cv::imencode(".jpg", frame.color, colour.data);
  EXPECT_EQ(errorField([&] { decodeCompressedColour(colour, "rgb/image/compressed", camera); }),
            "rgb/image/compressed.data");
  // A truncated JPEG (libjpeg fills the rest with grey) is refused as in the tools.
  colour.data.resize(colour.data.size() / 2);
  EXPECT_EQ(errorField([&] { decodeCompressedColour(colour, "rgb/image/compressed"); }), "rgb/image/compressed.data");

  // 32FC1 with a NaN quantisation parameter: no depth could come of it.
  cv::imencode(".png", cv::Mat(64, 64, CV_16UC1, cv::Scalar(500)), png);
  const float a = std::numeric_limits<float>::quiet_NaN(), b = 10.f;
  depth.format = "32FC1; compressedDepth png";
  depth.data.assign(12, 0);
  std::memcpy(depth.data.data() + 4, &a, 4);
  std::memcpy(depth.data.data() + 8, &b, 4);
  depth.data.insert(depth.data.end(), png.begin(), png.end());
  EXPECT_EQ(errorField([&] { decodeCompressedDepth(depth, "d"); }), "d.data");
}
