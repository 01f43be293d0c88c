#include "shipped_model.hpp"

#include <filesystem>
#include <system_error>

namespace cmhanet::tools {

std::string shippedModelPath() {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path installed = exe.parent_path() / ".." / ".." / "share" / "cmhanet_ros" / "models" / "cmhanet.pt";
    if (fs::exists(installed, error)) return fs::weakly_canonical(installed, error).string();
  }
  return CMHANET_SOURCE_MODEL;
}

}  // namespace cmhanet::tools
