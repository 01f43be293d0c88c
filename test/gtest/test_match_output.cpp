// The runtime's check of the network's match output (a model file is outside data).
#include <gtest/gtest.h>

#include <limits>

#include "../../src/model/match_output.hpp"
#include "cmhanet/model/cmhanet_model.hpp"

using cmhanet::model::correspondencesFromMatch;
using cmhanet::model::ModelError;

namespace {

std::string refusal(const at::Tensor& s, const at::Tensor& t, const at::Tensor& w, const at::Tensor& g) {
  try {
    correspondencesFromMatch(s, t, w, g);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(MatchOutput, WellFormedOutputBecomesCorrespondences) {
  const at::Tensor s = at::rand({5, 3}), t = at::rand({5, 3}), w = at::rand({5});
  const at::Tensor g = at::arange(5, at::kLong);
  const auto corr = correspondencesFromMatch(s, t, w, g);
  ASSERT_EQ(corr.size(), 5u);
  EXPECT_FLOAT_EQ(corr[3].source.y(), s[3][1].item<float>());
  EXPECT_FLOAT_EQ(corr[4].target.z(), t[4][2].item<float>());
  EXPECT_EQ(corr[2].group, 2);
  EXPECT_TRUE(correspondencesFromMatch(at::zeros({0, 3}), at::zeros({0, 3}), at::zeros({0}), at::zeros({0}, at::kLong))
                  .empty());
}

TEST(MatchOutput, WrongShapesTypesAndValuesAreNamed) {
  const at::Tensor s = at::rand({5, 3}), w = at::rand({5}), g = at::zeros({5}, at::kLong);
  const at::Tensor flat = at::zeros({3000000});
  EXPECT_NE(refusal(flat, flat, flat, at::zeros({3000000}, at::kLong)).find("'source'"), std::string::npos);
  EXPECT_NE(refusal(s, at::rand({4, 3}), w, g).find("'target': has shape (4, 3), expected (5, 3)"), std::string::npos);
  EXPECT_NE(refusal(s, s, at::rand({5, 1}), g).find("'weight'"), std::string::npos);
  EXPECT_NE(refusal(s, s, w, at::zeros({5})).find("'group': has dtype float"), std::string::npos);
  EXPECT_NE(refusal(s, s, w, at::full({5}, -1, at::kLong)).find("'group'"), std::string::npos);
  EXPECT_NE(refusal(s.to(at::kInt), s, w, g).find("'source': has dtype int"), std::string::npos);
  at::Tensor nan = s.clone();
  nan[1][2] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(refusal(nan, s, w, g).find("NaN"), std::string::npos);
  EXPECT_NE(refusal(at::Tensor(), s, w, g).find("missing"), std::string::npos);
}
