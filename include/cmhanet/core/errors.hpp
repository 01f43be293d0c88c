#pragma once
// Errors raised by the core on bad input. The ROS layer turns them into a
// throttled warning plus a status field; it never lets them crash the node.
#include <stdexcept>
#include <string>

namespace cmhanet {

/// Bad input from a caller. The message names the field and what was expected,
/// so that a user can fix the input without reading the source.
class InputError : public std::invalid_argument {
 public:
  InputError(const std::string& field, const std::string& problem)
      : std::invalid_argument(field + ": " + problem), field_(field) {}

  /// The offending field, e.g. "depth.encoding" or "intrinsics.fx".
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

}  // namespace cmhanet
