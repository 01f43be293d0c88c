#pragma once
// Reads private parameters one by one. A value of the wrong type or outside its
// range is refused with a message naming the parameter, and that parameter
// alone keeps its default: one typo must not reset the others (the frame, the
// model, the transports) or stop the nodelet from loading. Names set under the
// node's namespace that nothing reads are reported too (a misspelt name is
// otherwise silently ignored).
#include <ros/node_handle.h>

#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cmhanet/core/parameter_table.hpp"

namespace cmhanet_ros {

/// "" when the value is acceptable, else why not ("must be >= 1").
template <typename T>
using ParameterCheck = std::function<std::string(const T&)>;

class ParameterReader {
 public:
  explicit ParameterReader(const ros::NodeHandle& pnh) : pnh_(pnh) {}

  /// Overwrites `value` when the parameter is set, of type T and passes `check`;
  /// otherwise leaves it and, if it was set, records why. Returns whether it took the value.
  template <typename T>
  bool read(const std::string& name, T& value, const ParameterCheck<T>& check = nullptr) {
    known_.insert(name);
    if (!pnh_.hasParam(name)) return false;
    T got{};
    if (!pnh_.getParam(name, got)) {
      refuse(name, "expected " + typeName(got) + ", got " + setValue(name));
      return false;
    }
    if (const std::string why = check ? check(got) : std::string(); !why.empty()) {
      refuse(name, show(got) + " " + why + "; keeping the default " + show(value));
      return false;
    }
    value = got;
    return true;
  }

  /// Records a problem found across parameters (e.g. depth_min >= depth_max).
  void refuse(const std::string& name, const std::string& why) { problems_.push_back(name + ": " + why); }

  /// Parameter names read so far, e.g. to accept names other code reads.
  void declare(const std::string& name) { known_.insert(name); }

  const std::vector<std::string>& problems() const { return problems_; }

  /// Names under the private namespace that were never read or declared.
  std::vector<std::string> unknownNames() const;

 private:
  template <typename T>
  static std::string show(const T& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      return "'" + v + "'";
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      std::string s = "[";
      for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + show(v[k]);
      return s + "]";
    } else if constexpr (std::is_same_v<T, bool>) {
      return v ? "true" : "false";
    } else {
      std::ostringstream out;
      out << v;
      return out.str();
    }
  }
  template <typename T>
  static std::string typeName(const T&) {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    if constexpr (std::is_same_v<T, int>) return "an integer";
    if constexpr (std::is_same_v<T, double>) return "a number";
    if constexpr (std::is_same_v<T, std::string>) return "a string";
    if constexpr (std::is_same_v<T, std::vector<double>>) return "a list of numbers";
    return "another type";
  }
  /// The value as set, for a message (its XML-RPC text).
  std::string setValue(const std::string& name) const;

  ros::NodeHandle pnh_;
  std::set<std::string> known_;
  std::vector<std::string> problems_;
};

/// Reads the table's entry `p` into `options` under the entry's own type and
/// range (ParameterReader::read's rules); returns whether it took a value.
template <typename Options>
bool readParameter(ParameterReader& in, const cmhanet::Parameter<Options>& p, Options& options) {
  return std::visit(
      [&](auto fallback) {
        using T = decltype(fallback);
        T value = std::get<T>(p.get(options));
        const ParameterCheck<T> check = [&p](const T& v) { return cmhanet::parameterProblem(p, v); };
        if (!in.read(p.name, value, check)) return false;
        p.set(options, value);
        return true;
      },
      p.fallback);
}

}  // namespace cmhanet_ros
