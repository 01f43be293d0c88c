#pragma once
// The node's own parameters (frames, inputs, tracking, keyframes, display): one
// table, as registrationParameters() is the registrar's. loadNodeOptions reads
// both; `registration_node --parameters` prints both; config/cmhanet.yaml and
// doc/parameters.md are checked against them (test/python/test_parameters_doc.py).
#include <string>
#include <vector>

#include "cmhanet/core/parameter_table.hpp"
#include "cmhanet_ros/node_options.hpp"

namespace cmhanet_ros {

const std::vector<cmhanet::Parameter<NodeOptions>>& nodeParameters();

/// Both tables (the node's, then the registrar's) as JSON: name, group, type,
/// default, range or choices, meaning.
std::string parametersJson();

}  // namespace cmhanet_ros
