#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/registration/confidence.hpp"
#include "cmhanet/registration/registration.hpp"

using namespace cmhanet;

namespace {

// A confidence file whose network weights read the overlap alone (weight `w`,
// mean 0.5, scale 0.25) and whose classical weights are all 0 (p = 1/2).
std::string confidenceFile(const std::string& features, const std::string& scale = "0.25", double w = 2.0) {
  const size_t n = confidenceFeatureNames().size();
  std::string zeros, ones, mean, weights, scales;
  for (size_t k = 0; k < n; ++k) {
    const std::string sep = k ? ", " : "";
    zeros += sep + "0";
    ones += sep + "1";
    mean += sep + (k == 0 ? "0.5" : "0");
    scales += sep + (k == 0 ? scale : "1");
    weights += sep + (k == 0 ? std::to_string(w) : "0");
  }
  const std::string path = ::testing::TempDir() + "cmhanet_test.confidence.json";
  std::ofstream(path) << "{\"format\": 1, \"features\": " << features << ", \"min_confidence\": 0.9, "
                      << "\"model_hash\": \"abc\", \"front_ends\": {\"network\": {\"mean\": [" << mean
                      << "], \"scale\": [" << scales << "], \"weights\": [" << weights << "], \"bias\": 0.5},"
                      << "\"classical\": {\"mean\": [" << zeros << "], \"scale\": [" << ones << "], \"weights\": ["
                      << zeros << "], \"bias\": 0}}}";
  return path;
}

std::string names() {
  std::string out = "[";
  for (const auto& name : confidenceFeatureNames()) out += (out.size() > 1 ? ", \"" : "\"") + name + "\"";
  return out + "]";
}

}  // namespace

TEST(Confidence, IsTheLogisticOfTheStandardisedEvidence) {
  const ConfidenceModel model = ConfidenceModel::load(confidenceFile(names()));
  RegistrationResult r;
  r.overlap = 0.75;  // (0.75 - 0.5) / 0.25 = 1; z = 0.5 + 2 x 1
  EXPECT_NEAR(model.of(r, FrontEnd::Network), 1.0 / (1.0 + std::exp(-2.5)), 1e-12);
  EXPECT_NEAR(model.of(r, FrontEnd::Classical), 0.5, 1e-12);
  EXPECT_NEAR(model.of(r, FrontEnd::ClassicalFallback), 0.5, 1e-12);  // the classical weights
  EXPECT_DOUBLE_EQ(model.minConfidence(), 0.9);
  EXPECT_EQ(model.modelHash(), "abc");
}

TEST(Confidence, FeaturesOfAnUnjudgedColourAndEmptyCounts) {
  RegistrationResult r;  // colour agreement NaN: not judged
  const std::vector<double> f = confidenceFeatures(r);
  ASSERT_EQ(f.size(), confidenceFeatureNames().size());
  EXPECT_EQ(f[7], 0.0);
  EXPECT_EQ(f[8], 1.0);
  for (double v : f) EXPECT_TRUE(std::isfinite(v));
}

TEST(Confidence, RefusesAFileFittedOnOtherFeaturesOrWithBadNumbers) {
  EXPECT_THROW(ConfidenceModel::load(confidenceFile("[\"overlap\"]")), InputError);
  EXPECT_THROW(ConfidenceModel::load(confidenceFile(names(), "0")), InputError);
  EXPECT_THROW(ConfidenceModel::load(::testing::TempDir() + "no_such.confidence.json"), InputError);
  const std::string broken = ::testing::TempDir() + "broken.confidence.json";
  std::ofstream(broken) << "{\"features\": ";
  EXPECT_THROW(ConfidenceModel::load(broken), InputError);
}

TEST(Confidence, SitsBesideTheModelFile) {
  EXPECT_EQ(ConfidenceModel::pathFor("/a/cmhanet.pt"), "/a/cmhanet.confidence.json");
  EXPECT_EQ(ConfidenceModel::pathFor("/a/model"), "/a/model.confidence.json");
}

TEST(Confidence, IsRefusedForAnotherModelFile) {
  // The classical front end does not open the model, but reads the confidence beside it.
  const std::string model = ::testing::TempDir() + "cmhanet_test.pt";
  std::ofstream(model) << "not the model the weights were fitted with";
  confidenceFile(names());  // beside it, fitted for model "abc"
  RegistrationOptions options;
  options.model_path = model;
  try {
    Registrar registrar(options);
    FAIL() << "a confidence fitted for another model was taken";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "confidence");
  }
  std::remove(model.c_str());
  options.model_path = ::testing::TempDir() + "no_model_here.pt";
  EXPECT_EQ(Registrar(options).confidence(), nullptr);  // no file beside it: no confidence (NaN)
}
