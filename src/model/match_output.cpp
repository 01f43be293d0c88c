#include "match_output.hpp"

#include <limits>
#include <string>

#include "cmhanet/model/cmhanet_model.hpp"

namespace cmhanet::model {

namespace {

std::string shapeOf(const at::Tensor& t) {
  std::string s = "(";
  for (int64_t d = 0; d < t.dim(); ++d) s += (d ? ", " : "") + std::to_string(t.size(d));
  return s + ")";
}

void expect(bool ok, const std::string& name, const std::string& what) {
  if (!ok) throw ModelError("match output '" + name + "': " + what);
}

at::Tensor checkedFloats(const at::Tensor& t, const std::string& name, int64_t rows, int64_t cols) {
  expect(t.defined(), name, "missing");
  expect(t.is_floating_point(), name, "has dtype " + std::string(t.dtype().name()) + ", expected a float type");
  const bool shape_ok =
      cols > 0 ? t.dim() == 2 && t.size(0) == rows && t.size(1) == cols : t.dim() == 1 && t.size(0) == rows;
  expect(shape_ok, name, "has shape " + shapeOf(t) + ", expected (" + std::to_string(rows) + (cols > 0 ? ", 3)" : ")"));
  const at::Tensor f = t.to(at::kCPU).to(at::kFloat).contiguous();
  expect(bool(at::isfinite(f).all().item<bool>()), name, "holds NaN or infinite values");
  return f;
}

}  // namespace

Correspondences correspondencesFromMatch(const at::Tensor& source, const at::Tensor& target, const at::Tensor& weight,
                                         const at::Tensor& group) {
  expect(source.defined() && source.dim() == 2, "source",
         source.defined() ? "has shape " + shapeOf(source) + ", expected (N, 3)" : "missing");
  const int64_t n = source.size(0);
  const at::Tensor s = checkedFloats(source, "source", n, 3);
  const at::Tensor t = checkedFloats(target, "target", n, 3);
  const at::Tensor w = checkedFloats(weight, "weight", n, 0);
  expect(group.defined(), "group", "missing");
  expect(!group.is_floating_point() && !group.is_complex() && group.scalar_type() != at::kBool, "group",
         "has dtype " + std::string(group.dtype().name()) + ", expected an integer type");
  expect(group.dim() == 1 && group.size(0) == n, "group",
         "has shape " + shapeOf(group) + ", expected (" + std::to_string(n) + ")");
  const at::Tensor g = group.to(at::kCPU).to(at::kLong).contiguous();
  if (n > 0) {
    expect(g.min().item<int64_t>() >= 0 && g.max().item<int64_t>() <= std::numeric_limits<int>::max(), "group",
           "holds ids outside [0, 2^31)");
  }
  Correspondences corr(static_cast<size_t>(n));
  const float* sp = s.data_ptr<float>();
  const float* tp = t.data_ptr<float>();
  const float* wp = w.data_ptr<float>();
  const int64_t* gp = g.data_ptr<int64_t>();
  for (size_t k = 0; k < corr.size(); ++k) {
    corr[k].source = Eigen::Vector3f(sp[3 * k], sp[3 * k + 1], sp[3 * k + 2]);
    corr[k].target = Eigen::Vector3f(tp[3 * k], tp[3 * k + 1], tp[3 * k + 2]);
    corr[k].weight = wp[k];
    corr[k].group = static_cast<int>(gp[k]);
  }
  return corr;
}

}  // namespace cmhanet::model
