#pragma once
// The network's `match` output turned into correspondences, after checking it:
// a model file is data from outside, and its tensors must not be trusted to
// have the shapes, types or values the runtime reads (a 1-D "source" of 3e6
// values must not be read as 3e6 rows of three).
#include <ATen/ATen.h>

#include "cmhanet/features/correspondence.hpp"

namespace cmhanet::model {

/// source, target: float (N, 3); weight: float (N); group: integer (N), >= 0.
/// Every value finite. Throws ModelError naming the output and what is wrong.
Correspondences correspondencesFromMatch(const at::Tensor& source, const at::Tensor& target, const at::Tensor& weight,
                                         const at::Tensor& group);

}  // namespace cmhanet::model
