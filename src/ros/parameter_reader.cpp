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

}  // namespace cmhanet_ros
