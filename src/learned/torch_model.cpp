#include "learned/torch_model.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <fmt/format.h>

#include "core/error.h"
#include "learned/torch_plugin.h"

namespace dkvins::learned {
namespace fs = std::filesystem;

namespace {

// First bytes of a TorchScript archive: a zip file ("PK\x03\x04").
bool LooksLikeZip(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[4] = {0, 0, 0, 0};
  f.read(magic, 4);
  return f.gcount() == 4 && magic[0] == 'P' && magic[1] == 'K' && magic[2] == 3 && magic[3] == 4;
}

// Where libdkvins_torch.so is looked for, first hit wins: next to the running executable, then
// the build tree (DKVINS_TORCH_PLUGIN_PATH; empty when built without LibTorch). $DKVINS_TORCH_PLUGIN,
// when set, is the only place.
std::vector<fs::path> PluginCandidates() {
  if (const char* env = std::getenv("DKVINS_TORCH_PLUGIN"); env != nullptr && *env != '\0') return {fs::path(env)};
  std::vector<fs::path> c;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) c.push_back(exe.parent_path() / "libdkvins_torch.so");
  if (*DKVINS_TORCH_PLUGIN_PATH != '\0') c.emplace_back(DKVINS_TORCH_PLUGIN_PATH);
  return c;
}

const plugin::PluginApi& LoadPlugin() {
  std::string searched;
  for (const fs::path& p : PluginCandidates()) {
    searched += (searched.empty() ? "" : ", ") + p.string();
    if (!fs::is_regular_file(p)) continue;
    // Never closed: LibTorch does not support being unloaded.
    void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) throw ConfigError(fmt::format("the LibTorch plugin '{}' could not be loaded: {}", p.string(), ::dlerror()));
    auto entry = reinterpret_cast<plugin::EntryPointFn>(::dlsym(handle, plugin::kEntryPoint));
    const plugin::PluginApi* api = entry != nullptr ? entry() : nullptr;
    if (api == nullptr || api->abi_version != plugin::kAbiVersion)
      throw ConfigError(fmt::format("'{}' is not a LibTorch plugin of this dkvins build (rebuild it)", p.string()));
    return *api;
  }
  throw ConfigError(fmt::format("the learned front-ends need LibTorch, loaded at run time from libdkvins_torch.so: "
                                "not found ({}); built with dkvins where libtorch-dev is installed and "
                                "DKVINS_WITH_TORCH=ON",
                                searched.empty() ? "this build has none" : "searched " + searched));
}

// Loaded on first use; a failure is rethrown on every later use.
const plugin::PluginApi& Plugin() {
  static std::once_flag once;
  static const plugin::PluginApi* api = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    try {
      api = &LoadPlugin();
    } catch (const ConfigError& e) {
      failure = e.what();
    }
  });
  if (api == nullptr) throw ConfigError(failure);
  return *api;
}

}  // namespace

struct TorchModel::Impl {
  std::string path;
  std::string device_name;
  std::unique_ptr<plugin::PluginModule> module;
};

TorchModel::TorchModel(const std::string& path, const std::vector<ArgKind>& signature,
                       const TorchModelOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->device_name = options.device;
  if (options.device != "cpu" && options.device != "cuda")
    throw ConfigError(fmt::format("model '{}': device must be cpu or cuda, got '{}'", path, options.device));
  if (!fs::is_regular_file(path))
    throw ConfigError(fmt::format("model file '{}' not found; {}", path, HowToProduceModels()));
  if (!LooksLikeZip(path))
    throw ConfigError(fmt::format("model file '{}' is not a TorchScript archive (expected a zip written by "
                                  "torch.jit.save); {}",
                                  path, HowToProduceModels()));
  plugin::PluginFailure failure;
  impl_->module.reset(Plugin().load(path, signature, options, &failure));
  if (!impl_->module) throw ConfigError(failure.message);
}

TorchModel::~TorchModel() = default;

const std::string& TorchModel::path() const { return impl_->path; }
const std::string& TorchModel::device() const { return impl_->device_name; }

std::vector<HostTensor> TorchModel::Forward(const std::vector<Arg>& args, int num_outputs) const {
  std::vector<HostTensor> outputs;
  plugin::PluginFailure failure;
  if (!impl_->module->Forward(args, num_outputs, &outputs, &failure)) throw DataError(failure.message);
  return outputs;
}

std::string HowToProduceModels() {
  return "export them with `cmake --build <build> --target models` (needs ../shared/models and "
         "/usr/bin/python3 with torch), or download the weights that are not shipped here (DISK, "
         "LightGlue for DISK/ALIKED/SuperPoint) with scripts/fetch_models.sh; point learned.model_dir or "
         "$DKVINS_MODEL_DIR at the folder";
}

std::vector<std::string> ModelSearchDirs(const std::string& option_dir) {
  std::vector<std::string> dirs;
  if (!option_dir.empty()) dirs.push_back(option_dir);
  if (const char* env = std::getenv("DKVINS_MODEL_DIR"); env != nullptr && *env != '\0') dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back((exe.parent_path() / "models").string());
  dirs.emplace_back(DKVINS_BUILD_MODEL_DIR);
  return dirs;
}

std::string ResolveModelFile(const std::string& option_dir, const std::string& file) {
  const auto dirs = ModelSearchDirs(option_dir);
  // An explicit model_dir is authoritative: no silent fallback to another copy.
  if (!option_dir.empty()) {
    const fs::path p = fs::path(option_dir) / file;
    if (fs::is_regular_file(p)) return p.string();
    throw ConfigError(fmt::format("model '{}' not found in learned.model_dir '{}'; {}", file, option_dir,
                                  HowToProduceModels()));
  }
  std::string searched;
  for (const auto& d : dirs) {
    const fs::path p = fs::path(d) / file;
    if (fs::is_regular_file(p)) return p.string();
    searched += (searched.empty() ? "" : ", ") + d;
  }
  throw ConfigError(fmt::format("model '{}' not found (searched $DKVINS_MODEL_DIR, the executable's models/, the "
                                "build tree's models/: {}); {}",
                                file, searched, HowToProduceModels()));
}

void SetTorchThreads(int threads) { Plugin().set_threads(threads); }
int TorchThreads() { return Plugin().threads(); }
bool CudaAvailable() { return Plugin().cuda_available(); }

}  // namespace dkvins::learned
