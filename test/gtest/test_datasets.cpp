#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/datasets.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;
namespace fs = std::filesystem;

TEST(SevenScenes, ReadsShippedFrames) {
  SevenScenesDataset dataset(test::dataDir());
  ASSERT_EQ(dataset.size(), 80u);
  EXPECT_EQ(dataset.frameNumber(0), 100);
  EXPECT_EQ(dataset.frameNumber(79), 179);
  const RgbdFrame f = dataset.load(dataset.indexOf(100));
  EXPECT_EQ(f.depth.type(), CV_16UC1);
  EXPECT_EQ(f.color.type(), CV_8UC3);
  EXPECT_DOUBLE_EQ(f.depth_intrinsics.fx, 585.0);
  EXPECT_DOUBLE_EQ(f.depth_intrinsics.cy, 240.0);
  ASSERT_TRUE(f.pose);
  EXPECT_NEAR((*f.pose)(0, 0), 0.75356609, 1e-8);  // frame-000100.pose.txt
  EXPECT_NEAR((*f.pose)(2, 3), 0.51769805, 1e-8);
  EXPECT_THROW(dataset.indexOf(5), InputError);
}

TEST(SevenScenes, MissingFolderIsAnInputError) { EXPECT_THROW(SevenScenesDataset("/nonexistent/folder"), InputError); }

TEST(PairsFiles, ParsesPairsAndGtLog) {
  const fs::path dir = fs::temp_directory_path() / "cmhanet_test_pairs";
  fs::create_directories(dir);
  {
    std::ofstream pairs(dir / "pairs.txt");
    pairs << "# comment\n100 105 0.9 1 0 0 0.1 0 1 0 0 0 0 1 0 0 0 0 1\n";
    std::ofstream log(dir / "gt.log");
    log << "21 34 60\n1 0 0 0.5\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  }
  const auto pairs = readPairsFile((dir / "pairs.txt").string());
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].i, 100);
  EXPECT_EQ(pairs[0].j, 105);
  EXPECT_DOUBLE_EQ(pairs[0].overlap, 0.9);
  EXPECT_DOUBLE_EQ(pairs[0].T_j_i(0, 3), 0.1);
  const auto log = readGtLog((dir / "gt.log").string());
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].i, 34);  // source: P_21 = T P_34
  EXPECT_EQ(log[0].j, 21);
  EXPECT_DOUBLE_EQ(log[0].T_j_i(0, 3), 0.5);
  EXPECT_LT(log[0].overlap, 0.0);
  std::ofstream(dir / "bad.txt") << "1 2 0.5 1 0 0\n";
  EXPECT_THROW(readPairsFile((dir / "bad.txt").string()), InputError);
  fs::remove_all(dir);
}

TEST(Fragments, ReadsNpy) {
  const fs::path dir = fs::temp_directory_path() / "cmhanet_test_npy";
  fs::create_directories(dir);
  {
    // Hand-written .npy v1.0: float64, shape (2, 3).
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
    header += std::string(128 - 10 - header.size() - 1, ' ') + "\n";
    std::ofstream out(dir / "cloud_bin_7.npy", std::ios::binary);
    out.write("\x93NUMPY\x01\x00", 8);
    const uint16_t len = static_cast<uint16_t>(header.size());
    out.write(reinterpret_cast<const char*>(&len), 2);
    out << header;
    const double values[6] = {1, 2, 3, -4, 5.5, 6};
    out.write(reinterpret_cast<const char*>(values), sizeof(values));
  }
  const PointCloud cloud = readFragment(dir.string(), 7);
  ASSERT_EQ(cloud.size(), 2);
  EXPECT_FLOAT_EQ(cloud.points(1, 0), -4.f);
  EXPECT_FLOAT_EQ(cloud.points(1, 1), 5.5f);
  EXPECT_THROW(readFragment(dir.string(), 8), InputError);
  fs::remove_all(dir);
}

TEST(Tum, ReadsListsAndAssociates) {
  const fs::path dir = fs::temp_directory_path() / "cmhanet_test_tum";
  fs::create_directories(dir / "depth");
  fs::create_directories(dir / "rgb");
  // Reuse a shipped frame as TUM data: depth x5 (TUM scale 5000 per metre).
  const RgbdFrame src = test::shippedFrame(100);
  cv::Mat tum_depth;
  src.depth.convertTo(tum_depth, CV_16UC1, 5.0);
  cv::imwrite((dir / "depth/1.000.png").string(), tum_depth);
  cv::Mat bgr;
  cv::cvtColor(src.color, bgr, cv::COLOR_RGB2BGR);
  cv::imwrite((dir / "rgb/1.010.png").string(), bgr);
  std::ofstream(dir / "depth.txt") << "# depth\n1.000 depth/1.000.png\n";
  std::ofstream(dir / "rgb.txt") << "# rgb\n1.010 rgb/1.010.png\n";
  std::ofstream(dir / "groundtruth.txt") << "# gt\n1.005 1 2 3 0 0 0 1\n";
  TumDataset dataset(dir.string());
  ASSERT_EQ(dataset.size(), 1u);
  const RgbdFrame f = dataset.load(0);
  EXPECT_EQ(f.depth.type(), CV_32FC1);
  EXPECT_NEAR(f.depth.at<float>(300, 400), 2.187f, 1e-4);
  EXPECT_FALSE(f.color.empty());
  ASSERT_TRUE(f.pose);
  EXPECT_DOUBLE_EQ((*f.pose)(1, 3), 2.0);
  EXPECT_DOUBLE_EQ(f.depth_intrinsics.fx, 525.0);
  fs::remove_all(dir);
}
