#include "cmhanet/io/datasets.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/image_codec.hpp"

namespace fs = std::filesystem;

namespace cmhanet {

namespace {

std::vector<double> readNumbers(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open file");
  std::vector<double> values;
  double v;
  while (in >> v) values.push_back(v);
  return values;
}

Eigen::Matrix3d readK(const std::string& path) {
  const auto v = readNumbers(path);
  if (v.size() != 9) throw InputError(path, "expected a 3x3 matrix (9 numbers), got " + std::to_string(v.size()));
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = v[r * 3 + c];
  return K;
}

cv::Mat readImage(const std::string& path, int flags) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot read image");
  const std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decodeImage(bytes, path, {}, flags);
}

cv::Mat bgrToRgb(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

struct StampedLine {
  double stamp;
  std::vector<std::string> fields;
};

// TUM list files: "stamp field...", '#' comments.
std::vector<StampedLine> readStampedLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open file");
  std::vector<StampedLine> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    StampedLine entry;
    if (!(ss >> entry.stamp)) continue;
    std::string field;
    while (ss >> field) entry.fields.push_back(field);
    lines.push_back(std::move(entry));
  }
  std::sort(lines.begin(), lines.end(), [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  return lines;
}

const StampedLine* nearestStamp(const std::vector<StampedLine>& lines, double stamp, double max_offset) {
  auto it =
      std::lower_bound(lines.begin(), lines.end(), stamp, [](const StampedLine& l, double s) { return l.stamp < s; });
  const StampedLine* best = nullptr;
  for (auto c : {it, it == lines.begin() ? it : std::prev(it)}) {
    if (c == lines.end()) continue;
    if (std::abs(c->stamp - stamp) <= max_offset &&
        (!best || std::abs(c->stamp - stamp) < std::abs(best->stamp - stamp)))
      best = &*c;
  }
  return best;
}

}  // namespace

CameraIntrinsics readIntrinsics(const std::string& path, int width, int height) {
  return CameraIntrinsics::fromMatrix(readK(path), width, height);
}

Eigen::Matrix4d readMatrix4(const std::string& path) {
  const auto v = readNumbers(path);
  if (v.size() != 16) throw InputError(path, "expected a 4x4 matrix (16 numbers), got " + std::to_string(v.size()));
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = v[r * 4 + c];
  return T;
}

size_t RgbdDataset::indexOf(int number) const {
  for (size_t i = 0; i < size(); ++i)
    if (frameNumber(i) == number) return i;
  throw InputError("frame", "no frame number " + std::to_string(number) + " in the dataset");
}

SevenScenesDataset::SevenScenesDataset(const std::string& directory) : directory_(directory) {
  if (!fs::is_directory(directory)) throw InputError("frames", "'" + directory + "' is not a directory");
  const std::regex pattern(R"(frame-(\d{6})\.depth\.png)");
  for (const auto& entry : fs::directory_iterator(directory)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, pattern)) numbers_.push_back(std::stoi(m[1]));
  }
  if (numbers_.empty()) throw InputError("frames", "no frame-XXXXXX.depth.png in '" + directory + "'");
  std::sort(numbers_.begin(), numbers_.end());
  K_ = readK(directory + "/camera-intrinsics.txt");
}

RgbdFrame SevenScenesDataset::load(size_t index) const {
  char stem[32];
  std::snprintf(stem, sizeof(stem), "frame-%06d", numbers_.at(index));
  const std::string base = directory_ + "/" + stem;
  RgbdFrame frame;
  frame.depth = readImage(base + ".depth.png", cv::IMREAD_ANYDEPTH);
  if (frame.depth.type() != CV_16UC1) throw InputError(base + ".depth.png", "expected 16-bit depth in millimetres");
  for (const char* ext : {".color.jpg", ".color.png"})
    if (fs::exists(base + ext)) {
      frame.color = bgrToRgb(readImage(base + ext, cv::IMREAD_COLOR));
      break;
    }
  frame.depth_intrinsics = CameraIntrinsics::fromMatrix(K_, frame.depth.cols, frame.depth.rows);
  frame.color_intrinsics = frame.depth_intrinsics;
  // 7-Scenes gives one K; its colour is only roughly aligned with depth (10-20 px).
  frame.depth_registered_to_color = frame.color.empty() || frame.color.size() == frame.depth.size();
  frame.frame_id = stem;
  frame.stamp = numbers_.at(index) / 30.0;
  if (fs::exists(base + ".pose.txt")) frame.pose = readMatrix4(base + ".pose.txt");
  return frame;
}

TumDataset::TumDataset(const std::string& directory) : directory_(directory) {
  const auto depth = readStampedLines(directory + "/depth.txt");
  const auto rgb = readStampedLines(directory + "/rgb.txt");
  std::vector<StampedLine> truth;
  if (fs::exists(directory + "/groundtruth.txt")) truth = readStampedLines(directory + "/groundtruth.txt");
  K_ << 525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0;
  if (fs::exists(directory + "/camera-intrinsics.txt")) K_ = readK(directory + "/camera-intrinsics.txt");
  for (const auto& d : depth) {
    if (d.fields.empty()) continue;
    Entry e{d.stamp, d.fields[0], "", std::nullopt};
    if (const auto* c = nearestStamp(rgb, d.stamp, 0.02); c && !c->fields.empty()) e.rgb = c->fields[0];
    if (const auto* g = nearestStamp(truth, d.stamp, 0.02); g && g->fields.size() >= 7) {
      const auto& f = g->fields;
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      T.topLeftCorner<3, 3>() = Eigen::Quaterniond(std::stod(f[6]), std::stod(f[3]), std::stod(f[4]), std::stod(f[5]))
                                    .normalized()
                                    .toRotationMatrix();
      T.topRightCorner<3, 1>() << std::stod(f[0]), std::stod(f[1]), std::stod(f[2]);
      e.pose = T;
    }
    entries_.push_back(std::move(e));
  }
  if (entries_.empty()) throw InputError("frames", "no depth images listed in '" + directory + "/depth.txt'");
}

RgbdFrame TumDataset::load(size_t index) const {
  const Entry& e = entries_.at(index);
  RgbdFrame frame;
  const cv::Mat raw = readImage(directory_ + "/" + e.depth, cv::IMREAD_ANYDEPTH);
  if (raw.type() != CV_16UC1) throw InputError(e.depth, "expected 16-bit TUM depth (scale 5000)");
  raw.convertTo(frame.depth, CV_32FC1, 1.0 / 5000.0);  // 0 stays 0 (invalid)
  if (!e.rgb.empty()) frame.color = bgrToRgb(readImage(directory_ + "/" + e.rgb, cv::IMREAD_COLOR));
  frame.depth_intrinsics = CameraIntrinsics::fromMatrix(K_, frame.depth.cols, frame.depth.rows);
  frame.color_intrinsics = frame.depth_intrinsics;
  frame.depth_registered_to_color = true;
  frame.stamp = e.stamp;
  frame.frame_id = fs::path(e.depth).stem().string();
  frame.pose = e.pose;
  return frame;
}

std::unique_ptr<RgbdDataset> openRgbdDataset(const std::string& directory) {
  if (fs::exists(directory + "/depth.txt")) return std::make_unique<TumDataset>(directory);
  return std::make_unique<SevenScenesDataset>(directory);
}

std::vector<FramePair> readPairsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("pairs", "cannot open '" + path + "'");
  std::vector<FramePair> pairs;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    FramePair p;
    ss >> p.i >> p.j >> p.overlap;
    for (int k = 0; k < 16; ++k) ss >> p.T_j_i(k / 4, k % 4);
    if (!ss)
      throw InputError("pairs", path + ":" + std::to_string(line_number) + ": expected 'i j overlap' + 16 numbers");
    pairs.push_back(p);
  }
  return pairs;
}

std::vector<FramePair> readGtLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("pairs", "cannot open '" + path + "'");
  std::vector<FramePair> pairs;
  int i, j, n;
  while (in >> i >> j >> n) {
    Eigen::Matrix4d T;
    for (int k = 0; k < 16; ++k) in >> T(k / 4, k % 4);
    if (!in)
      throw InputError("pairs",
                       path + ": truncated 4x4 after header '" + std::to_string(i) + " " + std::to_string(j) + "'");
    FramePair p;
    p.i = j;  // source: P_i = T P_j maps fragment j into fragment i
    p.j = i;
    p.T_j_i = T;
    pairs.push_back(p);
  }
  return pairs;
}

}  // namespace cmhanet
