// loadModel(): the CMHANet runtime (libcmhanet_model.so, and libtorch with it)
// is loaded only when a model is asked for, so that the classical front end
// starts without the ~370 libraries libtorch pulls in.
#include <dlfcn.h>

#include <mutex>
#include <string>

#include "cmhanet/model/cmhanet_model.hpp"

namespace cmhanet::model {

namespace {

using Create = CmhanetModel* (*)(const ModelOptions*);
constexpr const char* kRuntime = "libcmhanet_model.so";

// Beside this library first (devel and install spaces keep them together),
// then wherever the dynamic loader looks. Never closed: libtorch does not unload.
Create runtime() {
  static std::mutex mutex;
  static Create create = nullptr;
  std::lock_guard<std::mutex> lock(mutex);
  if (create) return create;
  std::string tried;
  void* handle = nullptr;
  Dl_info self{};
  std::string beside;
  if (dladdr(reinterpret_cast<void*>(&runtime), &self) && self.dli_fname) {
    const std::string file = self.dli_fname;
    const size_t slash = file.rfind('/');
    if (slash != std::string::npos) beside = file.substr(0, slash + 1) + kRuntime;
  }
  for (const std::string& candidate : {beside, std::string(kRuntime)}) {
    if (candidate.empty()) continue;
    handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle) break;
    tried += std::string(tried.empty() ? "" : "; ") + dlerror();
  }
  if (!handle) throw ModelError(std::string("cannot load the CMHANet runtime ") + kRuntime + ": " + tried);
  create = reinterpret_cast<Create>(dlsym(handle, "cmhanet_model_create"));
  if (!create) throw ModelError(std::string(kRuntime) + " has no cmhanet_model_create: " + dlerror());
  return create;
}

}  // namespace

std::shared_ptr<const CmhanetModel> loadModel(const ModelOptions& options) {
  return std::shared_ptr<const CmhanetModel>(runtime()(&options));
}

}  // namespace cmhanet::model
