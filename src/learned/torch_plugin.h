// The boundary between TorchModel (linked into every dkvins binary) and LibTorch, which lives in
// a plugin, libdkvins_torch.so, loaded with dlopen the first time a model is used. Loading
// LibTorch costs ~0.7 s and ~100 MB at process start (its operator registry), which every run,
// tool and test paid even with the KLT front-end; now only the learned front-ends pay it.
// Nothing throws across the boundary: failures come back as PluginFailure and TorchModel
// turns them into ConfigError / DataError.
#pragma once

#include <string>
#include <vector>

#include "learned/torch_model.h"

namespace dkvins::learned::plugin {

inline constexpr int kAbiVersion = 1;

struct PluginFailure {
  bool config = true;  // true: a ConfigError (loading), false: a DataError (running)
  std::string message;
};

// One loaded TorchScript module.
class PluginModule {
 public:
  virtual ~PluginModule() = default;
  // false and *failure when the model fails or its outputs are off the contract.
  virtual bool Forward(const std::vector<TorchModel::Arg>& args, int num_outputs, std::vector<HostTensor>* outputs,
                       PluginFailure* failure) const = 0;
};

struct PluginApi {
  int abi_version = kAbiVersion;
  // nullptr and *failure when the file is not TorchScript, has another forward() signature, or
  // the device is unavailable. The caller owns the result.
  PluginModule* (*load)(const std::string& path, const std::vector<ArgKind>& signature,
                        const TorchModelOptions& options, PluginFailure* failure) = nullptr;
  void (*set_threads)(int threads) = nullptr;  // intra-op threads of the calling thread (OpenMP)
  int (*threads)() = nullptr;
  bool (*cuda_available)() = nullptr;
};

// The plugin's one exported symbol.
inline constexpr const char* kEntryPoint = "dkvins_torch_plugin_api";
using EntryPointFn = const PluginApi* (*)();

}  // namespace dkvins::learned::plugin
