// libdkvins_torch.so: TorchScript loading and forward() on LibTorch, behind the plain C++
// boundary of learned/torch_plugin.h. The only file of dkvins that includes torch headers.
#include "learned/torch_plugin.h"

#include <sstream>

#include <fmt/format.h>
#include <ATen/Parallel.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/cuda.h>
#include <torch/script.h>

namespace dkvins::learned::plugin {
namespace {

const char* KindName(ArgKind k) {
  switch (k) {
    case ArgKind::kTensor: return "Tensor";
    case ArgKind::kInt: return "int";
    case ArgKind::kFloat: return "float";
  }
  return "?";
}

bool Matches(const c10::TypePtr& t, ArgKind k) {
  switch (k) {
    case ArgKind::kTensor: return t->kind() == c10::TypeKind::TensorType;
    case ArgKind::kInt: return t->kind() == c10::TypeKind::IntType;
    case ArgKind::kFloat: return t->kind() == c10::TypeKind::FloatType;
  }
  return false;
}

std::string ExpectedSignature(const std::vector<ArgKind>& signature) {
  std::string s = "forward(self";
  for (ArgKind k : signature) s += fmt::format(", {}", KindName(k));
  return s + ")";
}

std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

void SetThreads(int threads) {
  if (threads > 0 && at::get_num_threads() != threads) at::set_num_threads(threads);
}

class Module : public PluginModule {
 public:
  Module(std::string path, torch::Device device, torch::jit::Module module, int threads)
      : path_(std::move(path)), device_(device), module_(std::move(module)), threads_(threads) {}

  bool Forward(const std::vector<TorchModel::Arg>& args, int num_outputs, std::vector<HostTensor>* outputs,
               PluginFailure* failure) const override {
    try {
      *outputs = Run(args, num_outputs);
      return true;
    } catch (const c10::Error& e) {
      *failure = {false, fmt::format("model '{}' failed: {}", path_, FirstLine(e.what_without_backtrace()))};
    } catch (const std::exception& e) {
      *failure = {false, e.what()};
    }
    return false;
  }

 private:
  std::vector<HostTensor> Run(const std::vector<TorchModel::Arg>& args, int num_outputs) const {
    // LibTorch's intra-op pool is OpenMP, whose thread count is per calling thread: a tracker
    // thread other than the one that loaded the model would otherwise run (and spin-wait) with
    // one OpenMP thread per core, whatever the configured count.
    SetThreads(threads_);
    torch::NoGradGuard no_grad;
    std::vector<torch::jit::IValue> inputs;
    inputs.reserve(args.size());
    for (const TorchModel::Arg& a : args) {
      if (const auto* t = std::get_if<HostTensor>(&a)) {
        torch::Tensor x;
        if (t->type == HostTensor::Type::kFloat32)
          x = torch::from_blob(const_cast<float*>(t->f32.data()), t->shape, torch::kFloat32);
        else
          x = torch::from_blob(const_cast<int64_t*>(t->i64.data()), t->shape, torch::kInt64);
        inputs.emplace_back(x.to(device_));
      } else if (const auto* i = std::get_if<int64_t>(&a)) {
        inputs.emplace_back(*i);
      } else {
        inputs.emplace_back(std::get<double>(a));
      }
    }
    const torch::jit::IValue out = module_.forward(inputs);
    if (!out.isTuple())
      throw std::runtime_error(fmt::format("model '{}' returned {} instead of a tuple of {} tensors", path_,
                                           out.tagKind(), num_outputs));
    const auto& elems = out.toTupleRef().elements();
    if (static_cast<int>(elems.size()) != num_outputs)
      throw std::runtime_error(fmt::format("model '{}' returned a tuple of {} values, expected {}", path_,
                                           elems.size(), num_outputs));
    std::vector<HostTensor> result(elems.size());
    for (size_t k = 0; k < elems.size(); ++k) result[k] = ToHost(elems[k], k);
    return result;
  }

  HostTensor ToHost(const torch::jit::IValue& v, size_t k) const {
    if (!v.isTensor())
      throw std::runtime_error(fmt::format("model '{}': output {} is {}, expected a tensor", path_, k, v.tagKind()));
    torch::Tensor t = v.toTensor().to(torch::kCPU).contiguous();
    HostTensor h;
    h.shape.assign(t.sizes().begin(), t.sizes().end());
    if (t.is_floating_point()) {
      t = t.to(torch::kFloat32);
      h.type = HostTensor::Type::kFloat32;
      h.f32.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    } else if (t.scalar_type() != torch::kBool && !t.is_complex()) {
      t = t.to(torch::kInt64);
      h.type = HostTensor::Type::kInt64;
      h.i64.assign(t.data_ptr<int64_t>(), t.data_ptr<int64_t>() + t.numel());
    } else {
      throw std::runtime_error(fmt::format("model '{}': output {} has unsupported type {}", path_, k,
                                           c10::toString(t.scalar_type())));
    }
    return h;
  }

  std::string path_;
  torch::Device device_;
  mutable torch::jit::Module module_;  // forward() is not const in LibTorch
  int threads_;
};

// The file exists and looks like a zip (checked by TorchModel before the plugin is asked).
PluginModule* Load(const std::string& path, const std::vector<ArgKind>& signature, const TorchModelOptions& options,
                   PluginFailure* failure) {
  torch::Device device(torch::kCPU);
  if (options.device == "cuda") {
    if (!torch::cuda::is_available()) {
      *failure = {true, fmt::format("model '{}': device 'cuda' requested but this LibTorch build has no usable "
                                    "CUDA device (use learned.device: cpu)",
                                    path)};
      return nullptr;
    }
    device = torch::Device(torch::kCUDA);
  }
  SetThreads(options.threads);
  torch::jit::setGraphExecutorOptimize(options.jit_optimize);
  torch::jit::Module module;
  try {
    module = torch::jit::load(path, device);
  } catch (const c10::Error& e) {
    *failure = {true, fmt::format("model file '{}' could not be loaded as TorchScript: {}", path,
                                  FirstLine(e.what_without_backtrace()))};
    return nullptr;
  }
  module.eval();
  auto method = module.find_method("forward");
  if (!method) {
    *failure = {true, fmt::format("model '{}' has no forward() method", path)};
    return nullptr;
  }
  const auto& schema = method->function().getSchema();
  const auto& args = schema.arguments();  // args[0] is self
  bool ok = args.size() == signature.size() + 1;
  for (size_t i = 0; ok && i < signature.size(); ++i) ok = Matches(args[i + 1].type(), signature[i]);
  if (!ok) {
    std::ostringstream got;
    got << schema;
    *failure = {true, fmt::format("model '{}' does not follow the expected contract: its forward is '{}', "
                                  "expected {}",
                                  path, got.str(), ExpectedSignature(signature))};
    return nullptr;
  }
  return new Module(path, device, std::move(module), options.threads);
}

int Threads() { return at::get_num_threads(); }
bool CudaAvailable() { return torch::cuda::is_available(); }

}  // namespace
}  // namespace dkvins::learned::plugin

extern "C" __attribute__((visibility("default"))) const dkvins::learned::plugin::PluginApi* dkvins_torch_plugin_api() {
  using namespace dkvins::learned::plugin;
  static const PluginApi api{kAbiVersion, &Load, &SetThreads, &Threads, &CudaAvailable};
  return &api;
}
