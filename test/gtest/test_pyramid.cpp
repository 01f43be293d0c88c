#include <gtest/gtest.h>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/features/kpconv_pyramid.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

TEST(VoxelGrid, AveragesPointsPerVoxel) {
  Points p(4, 3);
  p << 0.01, 0.01, 0.01,  //
      0.03, 0.03, 0.03,   // same 5 cm voxel as the first
      0.07, 0.0, 0.0,     //
      -0.01, 0.0, 0.0;    // negative side: its own voxel
  const Points g = gridSubsample(p, 0.05f);
  ASSERT_EQ(g.rows(), 3);
  EXPECT_NEAR(g(0, 0), 0.02, 1e-6);  // first-seen order
  EXPECT_NEAR(g(1, 0), 0.07, 1e-6);
  EXPECT_NEAR(g(2, 0), -0.01, 1e-6);
}

TEST(Pyramid, NeighbourCountsOnALine) {
  // 11 points 1 cm apart; radius 2.5 cm: inner points see 5 (themselves +-2), ends 3.
  Points line = Points::Zero(11, 3);
  for (int i = 0; i < 11; ++i) line(i, 0) = 0.01f * i;
  const NeighborIndices n = radiusNeighbors(line, line, 0.025f, 8);
  auto count = [&](int row) { return (n.row(row).array() < 11).count(); };
  EXPECT_EQ(count(0), 3);
  EXPECT_EQ(count(5), 5);
  EXPECT_EQ(n(5, 0), 5);   // closest first: itself
  EXPECT_EQ(n(5, 7), 11);  // padded with the support size
  const NeighborIndices limited = radiusNeighbors(line, line, 0.025f, 2);
  EXPECT_EQ((limited.row(5).array() < 11).count(), 2);
}

TEST(Pyramid, RealFrameIndicesAreValid) {
  const Points points = test::shippedPoints(120, 0.025f);
  PyramidOptions options;
  const KpconvPyramid pyramid = buildKpconvPyramid(points, options);
  ASSERT_EQ(pyramid.points.size(), 4u);
  ASSERT_EQ(pyramid.neighbors.size(), 4u);
  ASSERT_EQ(pyramid.subsampling.size(), 3u);
  ASSERT_EQ(pyramid.upsampling.size(), 3u);
  float radius = options.radius_factor * options.voxel;
  for (int s = 0; s < 4; ++s) {
    const auto& pts = pyramid.points[s];
    const auto& nb = pyramid.neighbors[s];
    if (s > 0) {
      EXPECT_LT(pts.rows(), pyramid.points[s - 1].rows());
    }
    ASSERT_EQ(nb.rows(), pts.rows());
    ASSERT_EQ(nb.cols(), options.neighbor_limits[s]);
    EXPECT_GE(nb.minCoeff(), 0);
    EXPECT_LE(nb.maxCoeff(), pts.rows());
    for (Eigen::Index q = 0; q < pts.rows(); q += 37) {
      EXPECT_EQ(nb(q, 0), q);  // a point is its own nearest neighbour
      for (int k = 0; k < nb.cols() && nb(q, k) < pts.rows(); ++k) {
        EXPECT_LE((pts.row(nb(q, k)) - pts.row(q)).norm(), radius * 1.0001f);
      }
    }
    if (s + 1 < 4) {
      const auto& coarse = pyramid.points[s + 1];
      EXPECT_EQ(pyramid.subsampling[s].rows(), coarse.rows());
      EXPECT_LE(pyramid.subsampling[s].maxCoeff(), pts.rows());
      EXPECT_EQ(pyramid.upsampling[s].rows(), pts.rows());
      EXPECT_EQ(pyramid.upsampling[s].cols(), 1);  // the decoder takes the nearest parent
      EXPECT_LE(pyramid.upsampling[s].maxCoeff(), coarse.rows());
      // Every fine point has a coarse parent within 2x radius.
      EXPECT_LT(pyramid.upsampling[s].col(0).maxCoeff(), coarse.rows());
    }
    radius *= 2;
  }
  // Stage 1 sits on a 5 cm grid: about a quarter of the 2.5 cm points or fewer.
  EXPECT_LT(pyramid.points[1].rows(), pyramid.points[0].rows() / 2);
}

TEST(Pyramid, SameIndicesOnOneOrTwoThreads) {
  // The searches run in parallel over queries; the result must not depend on it.
  const Points points = test::shippedPoints(120, 0.025f);
  PyramidOptions options;
  options.threads = 1;
  const KpconvPyramid one = buildKpconvPyramid(points, options);
  options.threads = 2;
  const KpconvPyramid two = buildKpconvPyramid(points, options);
  ASSERT_EQ(one.neighbors.size(), two.neighbors.size());
  for (size_t s = 0; s < one.neighbors.size(); ++s) EXPECT_TRUE(one.neighbors[s] == two.neighbors[s]) << s;
  for (size_t s = 0; s < one.subsampling.size(); ++s) {
    EXPECT_TRUE(one.subsampling[s] == two.subsampling[s]) << s;
    EXPECT_TRUE(one.upsampling[s] == two.upsampling[s]) << s;
  }
}

TEST(Pyramid, RejectsBadOptions) {
  PyramidOptions options;
  options.neighbor_limits = {38, 36};
  EXPECT_THROW(buildKpconvPyramid(test::shippedPoints(120, 0.05f), options), InputError);
  EXPECT_THROW(buildKpconvPyramid(Points(0, 3), PyramidOptions{}), InputError);
}
