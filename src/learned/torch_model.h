// Loads one exported TorchScript model and calls its forward() with plain C++ arguments.
// Errors are explicit: a missing file names the path and how to produce it, a file that is not
// TorchScript or whose forward() has another signature than the contract is a ConfigError at
// load time, outputs of the wrong kind are a DataError at call time.
#pragma once
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "learned/host_tensor.h"

namespace dkvins::learned {

struct TorchModelOptions {
  std::string device = "cpu";  // "cpu" or "cuda" (cuda: ConfigError when LibTorch has none)
  int threads = 0;             // intra-op threads of LibTorch (process-wide); 0 = leave as is
  // TorchScript graph-executor optimization (process-wide). Off by default: with it, the
  // profiling executor re-profiles and re-specializes for new input shapes (the number of
  // keypoints changes every frame), which costs seconds per new shape on a small CPU.
  bool jit_optimize = false;
};

// Type of one forward() argument (after self), checked against the scripted schema.
enum class ArgKind { kTensor, kInt, kFloat };

class TorchModel {
 public:
  using Arg = std::variant<HostTensor, int64_t, double>;

  // path: the .pt file. signature: the expected argument kinds of forward().
  // Throws ConfigError (missing file, not TorchScript, wrong signature, bad device).
  TorchModel(const std::string& path, const std::vector<ArgKind>& signature, const TorchModelOptions& options);
  ~TorchModel();
  TorchModel(const TorchModel&) = delete;
  TorchModel& operator=(const TorchModel&) = delete;

  // Runs forward() without autograd; the result must be a tuple of num_outputs tensors (each
  // returned as float32 or int64, on the host). Throws DataError otherwise or when the model
  // itself fails (the message carries the model path).
  std::vector<HostTensor> Forward(const std::vector<Arg>& args, int num_outputs) const;

  const std::string& path() const;
  const std::string& device() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Where the models live, first hit wins: option_dir (when not empty), $DKVINS_MODEL_DIR,
// <dir of the running executable>/models, <build tree>/models.
std::vector<std::string> ModelSearchDirs(const std::string& option_dir);
// The path of file in the first search dir that has it. Throws ConfigError naming every place
// searched and how to produce the models (`cmake --build <build> --target models`, or
// scripts/fetch_models.sh for weights that are not shipped in ../shared).
std::string ResolveModelFile(const std::string& option_dir, const std::string& file);
// Default value of that hint, used in the messages.
std::string HowToProduceModels();

// Threads LibTorch uses for intra-op parallelism (process-wide).
void SetTorchThreads(int threads);
int TorchThreads();
bool CudaAvailable();

}  // namespace dkvins::learned
