// cmhanet_py: the core's point and pyramid code for the training package, so
// that training and run time build the network's inputs with one implementation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cmhanet/depth_projection.hpp"
#include "cmhanet/errors.hpp"
#include "cmhanet/kpconv_pyramid.hpp"
#include "cmhanet/metrics.hpp"
#include "cmhanet/voxel_grid.hpp"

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

}  // namespace

PYBIND11_MODULE(cmhanet_py, m) {
  m.doc() = "cmhanet core (C++) for training: depth to points, grid subsampling, KPConv pyramid";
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
}
