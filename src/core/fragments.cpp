// 3DMatch fragments: cloud_bin_N.npy (as shipped by OverlapPredator) or .ply.
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <filesystem>
#include <fstream>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/datasets.hpp"

namespace fs = std::filesystem;

namespace cmhanet {

namespace {

// Minimal .npy reader for little-endian, C-order float32/float64 arrays of
// shape (N, 3) or wider (extra columns are ignored).
Points readNpyPoints(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  char magic[6];
  in.read(magic, 6);
  if (!in || std::string(magic, 6) != "\x93NUMPY") throw InputError(path, "not a .npy file");
  uint8_t version[2];
  in.read(reinterpret_cast<char*>(version), 2);
  uint32_t header_len = 0;
  if (version[0] == 1) {
    uint16_t len16 = 0;
    in.read(reinterpret_cast<char*>(&len16), 2);
    header_len = len16;
  } else {
    in.read(reinterpret_cast<char*>(&header_len), 4);
  }
  std::string header(header_len, ' ');
  in.read(header.data(), header_len);
  const bool f8 = header.find("'<f8'") != std::string::npos;
  const bool f4 = header.find("'<f4'") != std::string::npos;
  if (!f8 && !f4) throw InputError(path, "expected float32 or float64 data, header: " + header);
  if (header.find("'fortran_order': True") != std::string::npos)
    throw InputError(path, "Fortran order is not supported");
  const auto open = header.find('('), close = header.find(')');
  long rows = 0, cols = 0;
  if (open == std::string::npos || std::sscanf(header.c_str() + open, "(%ld, %ld)", &rows, &cols) != 2 || cols < 3)
    throw InputError(path, "expected shape (N, 3), header: " + header.substr(0, close + 1));
  Points points(rows, 3);
  std::vector<double> row(cols);
  std::vector<float> rowf(cols);
  for (long r = 0; r < rows; ++r) {
    if (f8) {
      in.read(reinterpret_cast<char*>(row.data()), cols * 8);
      for (int c = 0; c < 3; ++c) points(r, c) = static_cast<float>(row[c]);
    } else {
      in.read(reinterpret_cast<char*>(rowf.data()), cols * 4);
      for (int c = 0; c < 3; ++c) points(r, c) = rowf[c];
    }
  }
  if (!in) throw InputError(path, "file is shorter than its header says");
  return points;
}

Points readPlyPoints(const std::string& path) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  if (pcl::io::loadPLYFile(path, cloud) != 0 || cloud.empty()) throw InputError(path, "cannot read PLY points");
  Points points(cloud.size(), 3);
  for (size_t i = 0; i < cloud.size(); ++i) points.row(i) = cloud[i].getVector3fMap().transpose();
  return points;
}

}  // namespace

PointCloud readFragment(const std::string& directory, int number) {
  const std::string base = directory + "/cloud_bin_" + std::to_string(number);
  PointCloud cloud;
  if (fs::exists(base + ".npy"))
    cloud.points = readNpyPoints(base + ".npy");
  else if (fs::exists(base + ".ply"))
    cloud.points = readPlyPoints(base + ".ply");
  else
    throw InputError("fragment", "neither " + base + ".npy nor .ply exists");
  return cloud;
}

}  // namespace cmhanet
