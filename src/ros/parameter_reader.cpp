#include "cmhanet_ros/parameter_reader.hpp"

#include <XmlRpcValue.h>

namespace cmhanet_ros {

std::vector<std::string> ParameterReader::unknownNames() const {
  std::vector<std::string> all, unknown;
  if (!pnh_.getParamNames(all)) return unknown;
  const std::string prefix = pnh_.getNamespace() + "/";
  for (const std::string& name : all) {
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string own = name.substr(prefix.size());
    if (!known_.count(own)) unknown.push_back(own);
  }
  return unknown;
}

std::string ParameterReader::setValue(const std::string& name) const {
  XmlRpc::XmlRpcValue v;
  if (!pnh_.getParam(name, v)) return "(unreadable)";
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeString:
      return "the string '" + static_cast<std::string>(v) + "'";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a dictionary";
    default:
      return v.toXml();
  }
}

ParameterCheck<double> above(double lo) {
  return [lo](const double& v) {
    std::ostringstream why;
    if (!(v > lo) || !std::isfinite(v)) why << "must be a finite value > " << lo;
    return why.str();
  };
}

ParameterCheck<std::string> oneOf(const std::vector<std::string>& words) {
  return [words](const std::string& v) {
    for (const auto& w : words)
      if (v == w) return std::string();
    std::string why = "is none of";
    for (size_t k = 0; k < words.size(); ++k) why += (k ? ", '" : " '") + words[k] + "'";
    return why;
  };
}

}  // namespace cmhanet_ros
