// libFuzzer target: tensors of fuzzed rank, shape, dtype and values as the
// network's match output -> the runtime's check and conversion. A bad output
// may only ever surface as model::ModelError.
#include <fuzzer/FuzzedDataProvider.h>

#include "../../src/model/match_output.hpp"
#include "cmhanet/model/cmhanet_model.hpp"

namespace {

at::Tensor someTensor(FuzzedDataProvider& in, int64_t n) {
  if (in.ConsumeIntegralInRange<int>(0, 15) == 0) return at::Tensor();  // missing
  static const at::ScalarType kTypes[] = {at::kFloat, at::kDouble, at::kHalf, at::kInt,
                                          at::kLong,  at::kBool,   at::kByte};
  std::vector<int64_t> shape;
  const int rank = in.ConsumeIntegralInRange<int>(0, 3);
  for (int d = 0; d < rank; ++d) shape.push_back(in.ConsumeBool() ? (d == 0 ? n : 3) : in.ConsumeIntegralInRange(0, 9));
  at::Tensor t = at::empty(shape, at::kFloat);
  float* p = t.data_ptr<float>();
  for (int64_t k = 0; k < t.numel(); ++k) p[k] = in.ConsumeFloatingPoint<float>();
  return t.to(in.PickValueInArray(kTypes));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  const int64_t n = in.ConsumeIntegralInRange<int64_t>(0, 12);
  const at::Tensor s = someTensor(in, n), t = someTensor(in, n), w = someTensor(in, n), g = someTensor(in, n);
  try {
    cmhanet::model::correspondencesFromMatch(s, t, w, g);
  } catch (const cmhanet::model::ModelError&) {
  }
  return 0;
}
