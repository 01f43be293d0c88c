// cmhanet_py: the core's code for the Python side (training, the peers' bench,
// the tests), so that each rule has one implementation: the network's inputs
// (points, grid, pyramid), the estimator that ships (LGR), the metrics, the
// pairs files and the bench's summary per overlap band.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>

#include "bench_table.hpp"
#include "cmhanet/core/errors.hpp"
#include "cmhanet/estimation/estimators.hpp"
#include "cmhanet/features/kpconv_pyramid.hpp"
#include "cmhanet/geometry/depth_projection.hpp"
#include "cmhanet/geometry/voxel_grid.hpp"
#include "cmhanet/io/datasets.hpp"
#include "cmhanet/io/file_hash.hpp"
#include "cmhanet/registration/confidence.hpp"
#include "cmhanet/registration/metrics.hpp"
#include "cmhanet/registration/registration.hpp"

namespace py = pybind11;
using namespace cmhanet;

namespace {

// Depth (uint16 millimetres or float32 metres, H x W) -> N x 3 points.
Points depthToPointsPy(py::array depth, const Eigen::Matrix3d& K, float depth_min, float depth_max) {
  if (depth.ndim() != 2) throw InputError("depth", "expected a 2-D array");
  RgbdFrame frame;
  const int rows = static_cast<int>(depth.shape(0)), cols = static_cast<int>(depth.shape(1));
  if (py::isinstance<py::array_t<uint16_t>>(depth)) {
    auto a = py::array_t<uint16_t, py::array::c_style | py::array::forcecast>::ensure(depth);
    frame.depth = cv::Mat(rows, cols, CV_16UC1, const_cast<uint16_t*>(a.data())).clone();
  } else if (py::isinstance<py::array_t<float>>(depth)) {
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(depth);
    frame.depth = cv::Mat(rows, cols, CV_32FC1, const_cast<float*>(a.data())).clone();
  } else {
    throw InputError("depth.dtype", "expected uint16 (millimetres) or float32 (metres)");
  }
  frame.depth_intrinsics = CameraIntrinsics::fromMatrix(K, cols, rows);
  DepthOptions options;
  options.depth_min = depth_min;
  options.depth_max = depth_max;
  return depthToPoints(frame, options).points;
}

py::dict buildPyramidPy(const Points& points, int num_stages, float voxel, float radius_factor,
                        const std::vector<int>& neighbor_limits) {
  PyramidOptions options;
  options.num_stages = num_stages;
  options.voxel = voxel;
  options.radius_factor = radius_factor;
  options.neighbor_limits = neighbor_limits;
  const KpconvPyramid p = buildKpconvPyramid(points, options);
  py::dict out;
  out["points"] = p.points;
  out["neighbors"] = p.neighbors;
  out["subsampling"] = p.subsampling;
  out["upsampling"] = p.upsampling;
  return out;
}

// LGR with the options that ship (consensus candidates included) over the
// network's grouped matches; identity when it finds no pose.
Eigen::Matrix4d localToGlobalPy(const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>& source,
                                const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>& target,
                                const Eigen::VectorXf& weight, const Eigen::VectorXi& group, double acceptance_radius) {
  const Eigen::Index n = source.rows();
  if (target.rows() != n || weight.size() != n || group.size() != n)
    throw InputError("source/target/weight/group", "need one row per match each");
  Correspondences matches(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    matches[k].source = source.row(k).transpose();
    matches[k].target = target.row(k).transpose();
    matches[k].weight = weight[k];
    matches[k].group = group[k];
  }
  LgrOptions options;
  options.acceptance_radius = acceptance_radius;
  return localToGlobal(matches, options).T_target_source;
}

// The confidence's features of bench records (JSON text), one row a record: the
// fit reads what the registrar computes.
Eigen::MatrixXd confidenceFeaturesPy(const std::string& records_json) {
  const nlohmann::json records = nlohmann::json::parse(records_json);
  Eigen::MatrixXd x(records.size(), confidenceFeatureNames().size());
  for (size_t k = 0; k < records.size(); ++k) {
    const tools::PairRecord r = tools::recordFromJson(records[k]);
    RegistrationResult result;
    result.overlap = r.estimated_overlap;
    result.fitness = r.fitness;
    result.rmse = r.rmse;
    result.inlier_ratio = r.inlier_ratio;
    result.inliers = r.inliers;
    result.free_space = r.free_space;
    result.structure_overlap = r.structure_overlap;
    result.colour_agreement = r.colour_agreement;
    result.conditioning = r.conditioning;
    result.correspondences.resize(std::max(0, r.correspondences));
    const std::vector<double> f = confidenceFeatures(result);
    for (size_t c = 0; c < f.size(); ++c) x(k, c) = f[c];
  }
  return x;
}

py::list readPairsPy(const std::string& path) {
  py::list pairs;
  for (const FramePair& p : readPairsFile(path)) pairs.append(py::make_tuple(p.i, p.j, p.overlap, p.T_j_i));
  return pairs;
}

// The bench's records (JSON text, as cmhanet_bench writes them) summarised per band, as JSON text.
std::string summariseBenchPy(const std::string& records_json) {
  std::vector<tools::PairRecord> records;
  for (const auto& r : nlohmann::json::parse(records_json)) records.push_back(tools::recordFromJson(r));
  return tools::toJson("", {}, tools::summarise(records))["bands"].dump();
}

std::string formatBenchTablePy(const std::string& method, const std::string& bands_json) {
  std::vector<tools::BandSummary> bands;
  const nlohmann::json parsed = nlohmann::json::parse(bands_json);
  for (const tools::BandSummary& order : tools::summarise({}))  // the bands in the bench's order
    if (parsed.contains(order.name)) bands.push_back(tools::bandFromJson(order.name, parsed[order.name]));
  std::ostringstream out;
  tools::printTable(out, method, bands);
  return out.str();
}

}  // namespace

PYBIND11_MODULE(cmhanet_py, m) {
  m.doc() = "cmhanet core (C++) for Python: inputs, LGR, metrics, pairs files, bench summary";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  m.def("depth_to_points", &depthToPointsPy, py::arg("depth"), py::arg("K"), py::arg("depth_min") = 0.1f,
        py::arg("depth_max") = 4.0f, "Back-projects valid depth pixels (row-major order) to N x 3 float32 points.");
  m.def("grid_subsample", &gridSubsample, py::arg("points"), py::arg("voxel"),
        "One centroid per occupied voxel, voxels in order of first appearance.");
  m.def("overlap_ratio", &overlapRatio, py::arg("source"), py::arg("target"), py::arg("T_target_source"),
        py::arg("radius") = 0.05,
        "Share of source points with a target point within radius after T_target_source (the benchmark's "
        "overlap).");
  m.def("build_pyramid", &buildPyramidPy, py::arg("points"), py::arg("num_stages"), py::arg("voxel"),
        py::arg("radius_factor"), py::arg("neighbor_limits"),
        "KPConv inputs: per-stage points and neighbour/subsampling/upsampling index lists (padded with the "
        "support size).");
  m.def("local_to_global", &localToGlobalPy, py::arg("source"), py::arg("target"), py::arg("weight"), py::arg("group"),
        py::arg("acceptance_radius"),
        "The shipped LGR over grouped matches (N x 3 source and target, N weights and groups): T_target_source.");
  m.def("rotation_error_deg", &rotationErrorDeg, py::arg("estimate"), py::arg("truth"),
        "Geodesic angle between the rotations, degrees.");
  m.def("translation_error_m", &translationErrorM, py::arg("estimate"), py::arg("truth"),
        "Distance between the translations, metres.");
  m.def("is_registered", &isRegistered, py::arg("estimate"), py::arg("truth"), py::arg("max_rot_deg") = 15.0,
        py::arg("max_trans_m") = 0.3, "The registration-recall criterion (< 15 deg, < 0.3 m).");
  m.def("is_tightly_registered", &isTightlyRegistered, py::arg("estimate"), py::arg("truth"), "< 2 deg, < 5 cm.");
  m.def("read_pairs", &readPairsPy, py::arg("path"),
        "A pairs file as (i, j, overlap, T_j_i) tuples (overlap < 0 when the file gives none).");
  m.def("summarise_bench", &summariseBenchPy, py::arg("records_json"),
        "The bench's per-band summary (JSON text) of its records (JSON text).");
  m.def("format_bench_table", &formatBenchTablePy, py::arg("method"), py::arg("bands_json"),
        "The bench's table of a per-band summary (JSON text).");
  m.def("confidence_features", &confidenceFeaturesPy, py::arg("records_json"),
        "The registrar's confidence features of bench records (JSON text): one row a record.");
  m.def("file_hash", &fileHash, py::arg("path"), "FNV-1a 64 of a file (a model's hash), 16 hex digits.");
  m.def("confidence_feature_names", &confidenceFeatureNames, "The names of those features, in their order.");
}
