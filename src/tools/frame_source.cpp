#include "frame_source.hpp"

#include <algorithm>
#include <filesystem>
#include <map>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"

namespace fs = std::filesystem;

namespace cmhanet::tools {

namespace {

template <typename Item>
void keepOnlyIn(std::map<int, Item>& loaded, std::initializer_list<int> numbers) {
  for (auto it = loaded.begin(); it != loaded.end();)
    it = std::find(numbers.begin(), numbers.end(), it->first) == numbers.end() ? loaded.erase(it) : std::next(it);
}

template <typename Item>
const Item& loadedItem(const std::map<int, Item>& loaded, int number) {
  const auto it = loaded.find(number);
  if (it == loaded.end()) throw InputError("frame", "frame " + std::to_string(number) + " was not loaded");
  return it->second;
}

class RgbdSource : public FrameSource {
 public:
  RgbdSource(const std::string& directory, const DepthOptions& depth)
      : dataset_(openRgbdDataset(directory)), depth_(depth) {}

  void load(int number) override {
    if (!frames_.count(number)) frames_[number] = dataset_->load(dataset_->indexOf(number));
  }
  PreparedFrame prepare(int number, const Registrar& registrar) const override {
    return registrar.prepare(loadedItem(frames_, number));
  }
  Points points(int number) const override { return depthToPoints(loadedItem(frames_, number), depth_).points; }
  std::optional<Eigen::Matrix4d> pose(int number) const override { return loadedItem(frames_, number).pose; }
  const RgbdFrame* rgbd(int number) const override { return &loadedItem(frames_, number); }
  void keepOnly(std::initializer_list<int> numbers) override { keepOnlyIn(frames_, numbers); }

 private:
  std::unique_ptr<RgbdDataset> dataset_;
  DepthOptions depth_;
  std::map<int, RgbdFrame> frames_;
};

class FragmentSource : public FrameSource {
 public:
  explicit FragmentSource(const std::string& directory) : directory_(directory) {}

  void load(int number) override {
    if (!clouds_.count(number)) clouds_[number] = readFragment(directory_, number);
  }
  PreparedFrame prepare(int number, const Registrar& registrar) const override {
    return registrar.prepare(loadedItem(clouds_, number));
  }
  Points points(int number) const override { return loadedItem(clouds_, number).points; }
  std::optional<Eigen::Matrix4d> pose(int) const override { return std::nullopt; }
  const RgbdFrame* rgbd(int) const override { return nullptr; }
  void keepOnly(std::initializer_list<int> numbers) override { keepOnlyIn(clouds_, numbers); }

 private:
  std::string directory_;
  std::map<int, PointCloud> clouds_;
};

bool holdsFragments(const std::string& directory) {
  if (!fs::is_directory(directory)) return false;
  for (const auto& entry : fs::directory_iterator(directory))
    if (entry.path().filename().string().rfind("cloud_bin_", 0) == 0) return true;
  return false;
}

}  // namespace

std::unique_ptr<FrameSource> FrameSource::open(const std::string& directory, const DepthOptions& depth) {
  if (holdsFragments(directory)) return std::make_unique<FragmentSource>(directory);
  return std::make_unique<RgbdSource>(directory, depth);
}

}  // namespace cmhanet::tools
