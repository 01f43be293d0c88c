#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/odometry/keyframe_registration.hpp"
#include "cmhanet/odometry/loop_closure.hpp"
#include "cmhanet/odometry/map_archive.hpp"
#include "cmhanet/odometry/sequential_global.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "odometry_session.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;
using namespace cmhanet::odometry;
namespace fs = std::filesystem;

namespace {

/// A directory of its own under the system's temporary one, removed afterwards.
struct TemporaryDirectory {
  fs::path path;
  TemporaryDirectory() {
    path = fs::temp_directory_path() / ("cmhanet_map_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
  }
  ~TemporaryDirectory() { fs::remove_all(path); }
};

/// Two shipped frames and the step between them, as a map.
SavedMap twoKeyframeMap() {
  SavedMap map;
  map.model_hash = "classical";
  for (int number : {100, 120}) {
    const RgbdFrame frame = test::shippedFrame(number);
    SavedKeyframe k;
    k.id = static_cast<int>(map.keyframes.size());
    k.stamp = number / 30.0;
    k.T_map_keyframe = *frame.pose;
    k.frame = std::make_shared<const CompressedFrame>(CompressedFrame::compress(frame));
    k.appearance = describeAppearance(frame);
    map.keyframes.push_back(k);
  }
  PoseGraphEdge step{0, 1, map.keyframes[0].T_map_keyframe.inverse() * map.keyframes[1].T_map_keyframe,
                     Covariance6::Identity() * 1e-4, false};
  map.edges.push_back(step);
  return map;
}

std::string readText(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void writeText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

void replaceOnce(std::string& text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

std::string refusal(const fs::path& directory, const std::string& model_hash = "classical") {
  try {
    loadMap(directory.string(), model_hash);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CompressedFrame, DepthComesBackExactAndColourClose) {
  const RgbdFrame frame = test::shippedFrame(100);
  const CompressedFrame compressed = CompressedFrame::compress(frame);
  EXPECT_LT(compressed.bytes(), frame.depth.total() * 2 + frame.color.total() * 3) << "not compressed";
  const RgbdFrame back = compressed.decompress("frame");
  ASSERT_EQ(back.depth.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(back.depth, frame.depth, cv::NORM_INF), 0.0);
  ASSERT_EQ(back.color.size(), frame.color.size());
  EXPECT_LT(cv::norm(back.color, frame.color, cv::NORM_L1) / frame.color.total() / 3, 3.0) << "mean error per channel";
  EXPECT_EQ(back.depth_intrinsics.fx, frame.depth_intrinsics.fx);
  // The colour of another frame is not the same appearance.
  EXPECT_GT(appearanceSimilarity(describeAppearance(back), describeAppearance(frame)), 0.99);
  EXPECT_LT(appearanceSimilarity(describeAppearance(test::shippedFrame(170)), describeAppearance(frame)),
            appearanceSimilarity(describeAppearance(test::shippedFrame(102)), describeAppearance(frame)));
}

TEST(MapArchive, ASavedMapReadsBackAsItWasWritten) {
  const TemporaryDirectory dir;
  const SavedMap map = twoKeyframeMap();
  saveMap(map, dir.path.string());
  const SavedMap back = loadMap(dir.path.string(), "classical");
  ASSERT_EQ(back.keyframes.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(back.keyframes[k].id, map.keyframes[k].id);
    EXPECT_DOUBLE_EQ(back.keyframes[k].stamp, map.keyframes[k].stamp);
    EXPECT_LT((back.keyframes[k].T_map_keyframe - map.keyframes[k].T_map_keyframe).norm(), 1e-3);
    EXPECT_EQ(back.keyframes[k].frame->depth_png, map.keyframes[k].frame->depth_png);
    EXPECT_EQ(back.keyframes[k].frame->color_jpeg, map.keyframes[k].frame->color_jpeg);
    EXPECT_EQ(back.keyframes[k].appearance, map.keyframes[k].appearance);
  }
  ASSERT_EQ(back.edges.size(), 1u);
  EXPECT_LT((back.edges[0].T_from_to - map.edges[0].T_from_to).norm(), 1e-3);
  EXPECT_LT((back.edges[0].covariance - map.edges[0].covariance).norm(), 1e-15);
  // Saved again over itself: the older map is replaced whole.
  saveMap(back, dir.path.string());
  EXPECT_EQ(loadMap(dir.path.string(), "classical").keyframes.size(), 2u);
  EXPECT_FALSE(fs::exists(dir.path.string() + ".partial"));
}

TEST(MapArchive, AMapOfAnotherFormatOrModelIsRefused) {
  const TemporaryDirectory dir;
  saveMap(twoKeyframeMap(), dir.path.string());
  EXPECT_NE(refusal(dir.path, "0123456789abcdef").find("map_file.model_hash"), std::string::npos);
  std::string yaml = readText(dir.path / "map.yaml");
  replaceOnce(yaml, "format_version: 1", "format_version: 7");
  writeText(dir.path / "map.yaml", yaml);
  EXPECT_NE(refusal(dir.path).find("map_file.format_version"), std::string::npos) << refusal(dir.path);
  EXPECT_NE(refusal(dir.path / "nothing").find("no map.yaml"), std::string::npos);
}

TEST(MapArchive, ACorruptMapIsRefusedNamingTheField) {
  const TemporaryDirectory dir;
  saveMap(twoKeyframeMap(), dir.path.string());
  const std::string yaml = readText(dir.path / "map.yaml");
  // A depth image cut short.
  {
    const fs::path png = dir.path / "keyframes" / "000001.png";
    const std::string bytes = readText(png);
    writeText(png, bytes.substr(0, bytes.size() / 2));
    EXPECT_NE(refusal(dir.path).find("map_file.keyframes[1].depth"), std::string::npos) << refusal(dir.path);
  }
  saveMap(twoKeyframeMap(), dir.path.string());
  // An edge to a keyframe the map does not hold.
  std::string edited = yaml;
  replaceOnce(edited, "to: 1", "to: 5");
  writeText(dir.path / "map.yaml", edited);
  EXPECT_NE(refusal(dir.path).find("map_file.edges[0].to"), std::string::npos) << refusal(dir.path);
  // Not YAML at all.
  writeText(dir.path / "map.yaml", "{{{ not a map");
  EXPECT_NE(refusal(dir.path).find("map_file"), std::string::npos);
  // A camera with no focal length.
  edited = yaml;
  replaceOnce(edited, "fx: ", "fx: 0. #");
  writeText(dir.path / "map.yaml", edited);
  EXPECT_NE(refusal(dir.path).find("map_file.keyframes[0].depth_camera"), std::string::npos) << refusal(dir.path);
}

// ---- a second session in the first one's map, on real frames ----------------

TEST(LoopClosure, ASecondSessionIsLocalisedInTheMapTheFirstSaved) {
  // The first session walks the even shipped frames and saves its map; the second
  // walks the odd ones (the same place, other frames) with that map loaded.
  std::vector<int> even, odd;
  for (int n = 100; n <= 178; n += 2) even.push_back(n), odd.push_back(n + 1);
  const Registrar registrar;
  const TemporaryDirectory dir;
  // A store smaller than the map: the keyframes it lets go of stay in the map (one
  // per place: none within 5 cm and 5 degrees of another).
  const size_t stored = 4;
  test::OdometrySession first(registrar, stored);
  first.run(even);
  const SavedMap saved = first.loops.exportMap(modelHashOf(registrar));
  EXPECT_GT(saved.keyframes.size(), stored);
  EXPECT_LE(saved.keyframes.size(), first.truth.size());
  for (size_t a = 0; a < saved.keyframes.size(); ++a)
    for (size_t b = 0; b < a; ++b)
      EXPECT_FALSE(translationErrorM(saved.keyframes[a].T_map_keyframe, saved.keyframes[b].T_map_keyframe) < 0.05 &&
                   rotationErrorDeg(saved.keyframes[a].T_map_keyframe, saved.keyframes[b].T_map_keyframe) < 5.0)
          << "keyframes " << a << " and " << b << " in one place";
  saveMap(saved, dir.path.string());

  test::OdometrySession second(registrar, 100);
  second.loops.loadMap(loadMap(dir.path.string(), modelHashOf(registrar)));
  EXPECT_FALSE(second.loops.localised()) << "a loaded map before any keyframe registered to it";
  second.run(odd);
  const LoopClosureStats stats = second.loops.stats();
  ASSERT_TRUE(stats.localised) << stats.localisation_attempts << " attempts";
  EXPECT_EQ(stats.map_keyframes, static_cast<int>(saved.keyframes.size()));
  EXPECT_EQ(stats.localised_keyframe, second.truth.begin()->first) << "localised at its first keyframe";
  // Each of the second session's keyframes where the first session's map puts
  // it: the first session's nearest keyframe's map pose, times the ground truth
  // between the two frames (what the second session adds to the map's own error).
  const auto first_map = first.loops.mapPoses();
  int placed = 0;
  for (const auto& [id, keyframe] : second.loops.mapPoses()) {
    if (id < 0) continue;  // the loaded map's
    ++placed;
    const Eigen::Matrix4d& truth = second.truth.at(id);
    int nearest = first.truth.begin()->first;
    for (const auto& [first_id, first_truth] : first.truth)
      if (translationErrorM(first_truth, truth) < translationErrorM(first.truth.at(nearest), truth)) nearest = first_id;
    const Eigen::Matrix4d expected = first_map.at(nearest).T_map_keyframe * first.truth.at(nearest).inverse() * truth;
    EXPECT_LT(translationErrorM(keyframe.T_map_keyframe, expected), 0.03) << "keyframe " << id;
    EXPECT_LT(rotationErrorDeg(keyframe.T_map_keyframe, expected), 2.0) << "keyframe " << id;
  }
  EXPECT_EQ(placed, static_cast<int>(second.truth.size()));
  for (const LoopClosureEdge& closure : second.loops.closures()) EXPECT_LT(closure.from, 0) << "into the loaded map";
  // The second map holds the first's keyframes and the second's where the first
  // had none near (within 5 cm and 5 degrees), and loads again.
  saveMap(second.loops.exportMap(modelHashOf(registrar)), dir.path.string());
  const size_t both = loadMap(dir.path.string(), modelHashOf(registrar)).keyframes.size();
  EXPECT_GE(both, saved.keyframes.size());
  EXPECT_LT(both, saved.keyframes.size() + second.truth.size()) << "places seen twice kept twice";
}
