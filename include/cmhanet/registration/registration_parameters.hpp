#pragma once
// The registrar's parameters, one table for the node (~name) and the tools
// (--name-with-dashes): what each sets in RegistrationOptions, its default (the
// struct's own), range and meaning. The front end itself (a model file, or
// none) is chosen by each surface: the node's ~model, the tools' --method.
#include <vector>

#include "cmhanet/core/parameter_table.hpp"
#include "cmhanet/registration/registration.hpp"

namespace cmhanet {

/// In the order they apply: the grids before the ICP distances they reset.
const std::vector<Parameter<RegistrationOptions>>& registrationParameters();

/// Why a set of values cannot be used together ("" when it can): depth_min must
/// lie below depth_max.
std::string registrationOptionsProblem(const RegistrationOptions& options);

}  // namespace cmhanet
