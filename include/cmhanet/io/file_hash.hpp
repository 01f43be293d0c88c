#pragma once
#include <string>

namespace cmhanet {

/// FNV-1a 64 of a file's bytes, 16 hex digits: how a model file is named in the
/// diagnostics and in what was fitted for it (its confidence). "" when unreadable.
std::string fileHash(const std::string& path);

}  // namespace cmhanet
