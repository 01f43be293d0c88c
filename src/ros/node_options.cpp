#include "cmhanet_ros/node_options.hpp"

#include "cmhanet/core/errors.hpp"
#include "cmhanet/registration/registration_parameters.hpp"
#include "cmhanet_ros/node_parameters.hpp"
#include "cmhanet_ros/parameter_reader.hpp"

namespace cmhanet_ros {

NodeOptions loadNodeOptions(const ros::NodeHandle& pnh, ParameterReport* report) {
  NodeOptions o;
  ParameterReader in(pnh);
  in.declare("diagnostic_period");  // diagnostic_updater's own
  for (const auto& p : nodeParameters()) readParameter(in, p, o);
  // roslaunch cannot pass an empty arg from the command line: "none" stands for it.
  for (std::string* name : {&o.frame_id, &o.guess_frame_id, &o.model, &o.map_file})
    if (*name == "none") name->clear();
  // method "auto": the network when a model file is given, else the classical front end.
  cmhanet::RegistrationOptions& r = o.registration;
  r.method = o.method == "auto" ? (o.model.empty() ? "classical" : "cmhanet") : o.method;
  r.model_path = o.model;
  const cmhanet::RegistrationOptions defaults = r;
  for (const auto& p : cmhanet::registrationParameters()) readParameter(in, p, r);
  if (const std::string why = cmhanet::registrationOptionsProblem(r); !why.empty()) {
    in.refuse("depth_min/depth_max", why + "; keeping both defaults");
    r.depth = defaults.depth;
  }
  o.odometry.dense.depth = r.depth;
  if (report) {
    report->problems = in.problems();
    report->unknown = in.unknownNames();
  }
  return o;
}

}  // namespace cmhanet_ros
