#include "cmhanet/odometry/map_archive.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/image_codec.hpp"
#include "cmhanet/model/cmhanet_model.hpp"

namespace cmhanet::odometry {

namespace fs = std::filesystem;

namespace {

std::string imageName(int id, const char* extension) {
  std::ostringstream name;
  name << "keyframes/" << std::setw(6) << std::setfill('0') << id << extension;
  return name.str();
}

void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::vector<uint8_t> readBytes(const fs::path& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(field, "cannot read " + path.string());
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

template <typename Matrix>
cv::Mat toMat(const Matrix& m) {
  cv::Mat out;
  cv::eigen2cv(Eigen::MatrixXd(m), out);
  return out;
}

void writeCamera(cv::FileStorage& out, const char* name, const CameraIntrinsics& c) {
  out << name << "{"
      << "fx" << c.fx << "fy" << c.fy << "cx" << c.cx << "cy" << c.cy << "width" << c.width << "height" << c.height
      << "}";
}

/// A node that must be there, or the field it is missing from is named.
cv::FileNode required(const cv::FileNode& parent, const char* key, const std::string& field) {
  const cv::FileNode node = parent[key];
  if (node.empty()) throw InputError(field + "." + key, "missing");
  return node;
}

double number(const cv::FileNode& parent, const char* key, const std::string& field) {
  const cv::FileNode node = required(parent, key, field);
  if (!node.isReal() && !node.isInt()) throw InputError(field + "." + key, "a number expected");
  const double value = static_cast<double>(node);
  if (!std::isfinite(value)) throw InputError(field + "." + key, "not finite");
  return value;
}

int integer(const cv::FileNode& parent, const char* key, const std::string& field) {
  const cv::FileNode node = required(parent, key, field);
  if (!node.isInt()) throw InputError(field + "." + key, "an integer expected");
  return static_cast<int>(node);
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> matrix(const cv::FileNode& parent, const char* key, const std::string& field) {
  cv::Mat m;
  try {
    required(parent, key, field) >> m;
  } catch (const cv::Exception&) {
    throw InputError(field + "." + key, "not a matrix");
  }
  if (m.rows != Rows || m.cols != Cols || m.channels() != 1)
    throw InputError(field + "." + key,
                     "a " + std::to_string(Rows) + " x " + std::to_string(Cols) + " matrix expected");
  m.convertTo(m, CV_64F);
  if (!cv::checkRange(m)) throw InputError(field + "." + key, "holds a NaN or infinite value");
  Eigen::Matrix<double, Rows, Cols> out;
  cv::cv2eigen(m, out);
  return out;
}

/// A rigid transform, its rotation made exactly orthonormal (poses from a
/// ground-truth file, written to 8 digits, are off by up to 1e-4).
Eigen::Matrix4d rigid(const cv::FileNode& parent, const char* key, const std::string& field) {
  Eigen::Matrix4d T = matrix<4, 4>(parent, key, field);
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0.0 ||
      (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw InputError(field + "." + key, "not a rigid transform");
  T.topLeftCorner<3, 3>() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  return T;
}

CameraIntrinsics camera(const cv::FileNode& parent, const char* key, const std::string& field) {
  const std::string name = field + "." + key;
  const cv::FileNode node = required(parent, key, field);
  CameraIntrinsics c;
  c.fx = number(node, "fx", name), c.fy = number(node, "fy", name);
  c.cx = number(node, "cx", name), c.cy = number(node, "cy", name);
  c.width = integer(node, "width", name), c.height = integer(node, "height", name);
  c.validate(name);
  return c;
}

/// The image's header must say the size its camera does (decoded in full only when used).
std::vector<uint8_t> image(const fs::path& directory, const std::string& name, const CameraIntrinsics& c,
                           const std::string& field) {
  std::vector<uint8_t> bytes = readBytes(directory / name, field);
  const ImageHeader h = readImageHeader(bytes.data(), bytes.size(), field);
  checkImageComplete(bytes.data(), bytes.size(), field);
  if (h.width != static_cast<uint32_t>(c.width) || h.height != static_cast<uint32_t>(c.height))
    throw InputError(field, name + " is " + std::to_string(h.width) + " x " + std::to_string(h.height) +
                                ", its camera " + std::to_string(c.width) + " x " + std::to_string(c.height));
  return bytes;
}

SavedKeyframe readKeyframe(const cv::FileNode& node, const fs::path& directory, const std::string& field) {
  SavedKeyframe k;
  k.id = integer(node, "id", field);
  k.stamp = number(node, "stamp", field);
  k.T_map_keyframe = rigid(node, "pose", field);
  auto frame = std::make_shared<CompressedFrame>();
  frame->stamp = k.stamp;
  frame->frame_id = static_cast<std::string>(required(node, "frame_id", field));
  frame->depth_intrinsics = camera(node, "depth_camera", field);
  frame->depth_registered_to_color = integer(node, "depth_registered_to_color", field) != 0;
  frame->color_intrinsics =
      frame->depth_registered_to_color ? frame->depth_intrinsics : camera(node, "color_camera", field);
  frame->T_color_depth = Eigen::Isometry3d(rigid(node, "T_color_depth", field));
  frame->depth_png = image(directory, imageName(k.id, ".png"), frame->depth_intrinsics, field + ".depth");
  if (integer(node, "has_color", field) != 0)
    frame->color_jpeg = image(directory, imageName(k.id, ".jpg"), frame->color_intrinsics, field + ".color");
  k.frame = frame;
  cv::Mat appearance;
  node["appearance"] >> appearance;
  if (!appearance.empty()) {
    if (appearance.type() != CV_32F || appearance.rows != 1 || !cv::checkRange(appearance))
      throw InputError(field + ".appearance", "a row of finite floats expected");
    k.appearance = Eigen::Map<const Eigen::VectorXf>(appearance.ptr<float>(), appearance.cols);
  }
  return k;
}

PoseGraphEdge readEdge(const cv::FileNode& node, const std::set<int>& ids, const std::string& field) {
  PoseGraphEdge e;
  e.from = integer(node, "from", field);
  e.to = integer(node, "to", field);
  for (const auto& [id, key] : {std::pair{e.from, "from"}, std::pair{e.to, "to"}})
    if (!ids.count(id)) throw InputError(field + "." + key, "no keyframe " + std::to_string(id) + " in the map");
  e.loop = integer(node, "loop", field) != 0;
  e.T_from_to = rigid(node, "transform", field);
  e.covariance = matrix<6, 6>(node, "covariance", field);
  const Eigen::LLT<Covariance6> llt(0.5 * (e.covariance + e.covariance.transpose()));
  if (llt.info() != Eigen::Success) throw InputError(field + ".covariance", "not positive definite");
  return e;
}

}  // namespace

std::string modelHashOf(const cmhanet::Registrar& registrar) {
  const auto* network = registrar.network();
  return network ? network->hash() : "classical";
}

void saveMap(const SavedMap& map, const std::string& directory) {
  const fs::path target(directory);
  if (target.empty()) throw std::runtime_error("no directory given for the map");
  const fs::path partial = target.string() + ".partial";
  std::error_code ignored;
  fs::remove_all(partial, ignored);
  fs::create_directories(partial / "keyframes");
  cv::FileStorage out((partial / "map.yaml").string(), cv::FileStorage::WRITE);
  if (!out.isOpened()) throw std::runtime_error("cannot write " + (partial / "map.yaml").string());
  out << "format_version" << SavedMap::kFormatVersion << "model_hash" << map.model_hash;
  out << "keyframes"
      << "[";
  for (const SavedKeyframe& k : map.keyframes) {
    if (!k.frame) throw std::runtime_error("keyframe " + std::to_string(k.id) + " has no frame to save");
    const CompressedFrame& f = *k.frame;
    out << "{"
        << "id" << k.id << "stamp" << k.stamp << "frame_id" << f.frame_id << "pose" << toMat(k.T_map_keyframe);
    writeCamera(out, "depth_camera", f.depth_intrinsics);
    out << "depth_registered_to_color" << static_cast<int>(f.depth_registered_to_color);
    if (!f.depth_registered_to_color) writeCamera(out, "color_camera", f.color_intrinsics);
    out << "T_color_depth" << toMat(f.T_color_depth.matrix()) << "has_color" << static_cast<int>(!f.color_jpeg.empty());
    if (k.appearance.size() > 0)
      out << "appearance"
          << cv::Mat(1, static_cast<int>(k.appearance.size()), CV_32F, const_cast<float*>(k.appearance.data()));
    out << "}";
    writeBytes(partial / imageName(k.id, ".png"), f.depth_png);
    if (!f.color_jpeg.empty()) writeBytes(partial / imageName(k.id, ".jpg"), f.color_jpeg);
  }
  out << "]"
      << "edges"
      << "[";
  for (const PoseGraphEdge& e : map.edges)
    out << "{"
        << "from" << e.from << "to" << e.to << "loop" << static_cast<int>(e.loop) << "transform" << toMat(e.T_from_to)
        << "covariance" << toMat(e.covariance) << "}";
  out << "]";
  out.release();
  fs::remove_all(target, ignored);
  fs::rename(partial, target);
}

SavedMap loadMap(const std::string& directory, const std::string& model_hash) {
  const std::string field = "map_file";
  const fs::path root(directory);
  const fs::path yaml = root / "map.yaml";
  if (!fs::is_regular_file(yaml)) throw InputError(field, "no map.yaml in '" + directory + "'");
  cv::FileStorage in;
  try {
    in.open(yaml.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(field, yaml.string() + " cannot be parsed: " + e.what());
  }
  if (!in.isOpened()) throw InputError(field, "cannot read " + yaml.string());
  const cv::FileNode top = in.root();
  const int version = integer(top, "format_version", field);
  if (version != SavedMap::kFormatVersion)
    throw InputError(field + ".format_version", "the map has format " + std::to_string(version) +
                                                    ", this node reads format " +
                                                    std::to_string(SavedMap::kFormatVersion));
  SavedMap map;
  map.model_hash = static_cast<std::string>(required(top, "model_hash", field));
  if (map.model_hash != model_hash)
    throw InputError(field + ".model_hash", "the map was made with model " + map.model_hash + ", this node runs " +
                                                model_hash + ": its closures and keyframes would not be comparable");
  const cv::FileNode keyframes = required(top, "keyframes", field);
  if (!keyframes.isSeq()) throw InputError(field + ".keyframes", "a list expected");
  std::set<int> ids;
  for (int i = 0; i < static_cast<int>(keyframes.size()); ++i) {
    const std::string name = field + ".keyframes[" + std::to_string(i) + "]";
    map.keyframes.push_back(readKeyframe(keyframes[i], root, name));
    if (!ids.insert(map.keyframes.back().id).second) throw InputError(name + ".id", "repeated");
  }
  const cv::FileNode edges = required(top, "edges", field);
  if (!edges.isSeq()) throw InputError(field + ".edges", "a list expected");
  for (int i = 0; i < static_cast<int>(edges.size()); ++i)
    map.edges.push_back(readEdge(edges[i], ids, field + ".edges[" + std::to_string(i) + "]"));
  return map;
}

}  // namespace cmhanet::odometry
