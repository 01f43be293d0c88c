#pragma once
// Readers for the RGB-D dataset layouts the tools accept.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cmhanet/geometry/point_cloud.hpp"
#include "cmhanet/geometry/rgbd_frame.hpp"

namespace cmhanet {

/// Parses a 3x3 K (whitespace separated, as in camera-intrinsics.txt).
CameraIntrinsics readIntrinsics(const std::string& path, int width, int height);
/// Parses a 4x4 matrix written as 4 lines of 4 numbers.
Eigen::Matrix4d readMatrix4(const std::string& path);

/// A sequence of frames, addressed by index.
class RgbdDataset {
 public:
  virtual ~RgbdDataset() = default;
  virtual size_t size() const = 0;
  /// Loads frame `index` (depth, colour, intrinsics, ground-truth pose).
  virtual RgbdFrame load(size_t index) const = 0;
  /// Human-readable id of frame `index` (the number in the file name).
  virtual int frameNumber(size_t index) const = 0;
  /// Index of the frame whose number is `number`; throws InputError if absent.
  size_t indexOf(int number) const;
};

/// 7-Scenes / 3DMatch RGB-D layout: frame-XXXXXX.{color.jpg|color.png,
/// depth.png, pose.txt} and camera-intrinsics.txt; depth in millimetres.
class SevenScenesDataset : public RgbdDataset {
 public:
  explicit SevenScenesDataset(const std::string& directory);
  size_t size() const override { return numbers_.size(); }
  RgbdFrame load(size_t index) const override;
  int frameNumber(size_t index) const override { return numbers_.at(index); }

 private:
  std::string directory_;
  std::vector<int> numbers_;
  Eigen::Matrix3d K_;
};

/// TUM RGB-D layout: rgb.txt, depth.txt, groundtruth.txt (timestamp tx ty tz qx
/// qy qz qw), depth scale 5000. Colour and ground truth are associated to each
/// depth image by nearest stamp (max 20 ms). Intrinsics from
/// camera-intrinsics.txt when present, else the TUM default (525, 525, 319.5, 239.5).
class TumDataset : public RgbdDataset {
 public:
  explicit TumDataset(const std::string& directory);
  size_t size() const override { return entries_.size(); }
  RgbdFrame load(size_t index) const override;
  int frameNumber(size_t index) const override { return static_cast<int>(index); }

 private:
  struct Entry {
    double stamp;
    std::string depth, rgb;
    std::optional<Eigen::Matrix4d> pose;
  };
  std::string directory_;
  std::vector<Entry> entries_;
  Eigen::Matrix3d K_;
};

/// Opens `directory` as 7-Scenes or TUM, whichever layout it holds.
std::unique_ptr<RgbdDataset> openRgbdDataset(const std::string& directory);

/// One benchmark pair: register frame i (source) onto frame j (target).
struct FramePair {
  int i = 0, j = 0;
  double overlap = -1.0;  ///< < 0 when the file gives none
  Eigen::Matrix4d T_j_i = Eigen::Matrix4d::Identity();
};

/// Pairs file (`i j overlap T00 ... T33`, one per line, '#' comments).
std::vector<FramePair> readPairsFile(const std::string& path);

/// 3DMatch gt.log: blocks of "i j n" + 4x4 with P_i = T P_j; returned as pairs
/// with source j (pair.i = j) and target i, so T_j_i keeps its meaning "source into target".
std::vector<FramePair> readGtLog(const std::string& path);

/// 3DMatch fragment `cloud_bin_N` from .npy (float64/float32 N x 3) or .ply.
PointCloud readFragment(const std::string& directory, int number);

}  // namespace cmhanet
