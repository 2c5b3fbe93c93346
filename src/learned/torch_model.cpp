#include "learned/torch_model.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <torch/cuda.h>
#include <ATen/Parallel.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/script.h>

#include "core/error.h"

namespace dkvins::learned {
namespace fs = std::filesystem;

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

// First bytes of a TorchScript archive: a zip file ("PK\x03\x04").
bool LooksLikeZip(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[4] = {0, 0, 0, 0};
  f.read(magic, 4);
  return f.gcount() == 4 && magic[0] == 'P' && magic[1] == 'K' && magic[2] == 3 && magic[3] == 4;
}

std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

struct TorchModel::Impl {
  std::string path;
  std::string device_name;
  torch::Device device{torch::kCPU};
  torch::jit::Module module;
  int threads = 0;  // > 0: applied in every thread that calls Forward
};

TorchModel::TorchModel(const std::string& path, const std::vector<ArgKind>& signature,
                       const TorchModelOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->device_name = options.device;
  if (options.device == "cuda") {
    if (!torch::cuda::is_available())
      throw ConfigError(fmt::format("model '{}': device 'cuda' requested but this LibTorch build has no usable "
                                    "CUDA device (use learned.device: cpu)",
                                    path));
    impl_->device = torch::Device(torch::kCUDA);
  } else if (options.device != "cpu") {
    throw ConfigError(fmt::format("model '{}': device must be cpu or cuda, got '{}'", path, options.device));
  }
  impl_->threads = options.threads;
  if (options.threads > 0) SetTorchThreads(options.threads);
  torch::jit::setGraphExecutorOptimize(options.jit_optimize);
  if (!fs::is_regular_file(path))
    throw ConfigError(fmt::format("model file '{}' not found; {}", path, HowToProduceModels()));
  if (!LooksLikeZip(path))
    throw ConfigError(fmt::format("model file '{}' is not a TorchScript archive (expected a zip written by "
                                  "torch.jit.save); {}",
                                  path, HowToProduceModels()));
  try {
    impl_->module = torch::jit::load(path, impl_->device);
  } catch (const c10::Error& e) {
    throw ConfigError(fmt::format("model file '{}' could not be loaded as TorchScript: {}", path,
                                  FirstLine(e.what_without_backtrace())));
  }
  impl_->module.eval();
  auto method = impl_->module.find_method("forward");
  if (!method) throw ConfigError(fmt::format("model '{}' has no forward() method", path));
  const auto& schema = method->function().getSchema();
  const auto& args = schema.arguments();  // args[0] is self
  bool ok = args.size() == signature.size() + 1;
  for (size_t i = 0; ok && i < signature.size(); ++i) ok = Matches(args[i + 1].type(), signature[i]);
  if (!ok) {
    std::ostringstream got;
    got << schema;
    throw ConfigError(fmt::format("model '{}' does not follow the expected contract: its forward is '{}', "
                                  "expected {}",
                                  path, got.str(), ExpectedSignature(signature)));
  }
}

TorchModel::~TorchModel() = default;

const std::string& TorchModel::path() const { return impl_->path; }
const std::string& TorchModel::device() const { return impl_->device_name; }

std::vector<HostTensor> TorchModel::Forward(const std::vector<Arg>& args, int num_outputs) const {
  // LibTorch's intra-op pool is OpenMP, whose thread count is per calling thread: a tracker
  // thread other than the one that loaded the model would otherwise run (and spin-wait) with
  // one OpenMP thread per core, whatever the configured count.
  SetTorchThreads(impl_->threads);
  torch::NoGradGuard no_grad;
  std::vector<torch::jit::IValue> inputs;
  inputs.reserve(args.size());
  for (const Arg& a : args) {
    if (const auto* t = std::get_if<HostTensor>(&a)) {
      torch::Tensor x;
      if (t->type == HostTensor::Type::kFloat32)
        x = torch::from_blob(const_cast<float*>(t->f32.data()), t->shape, torch::kFloat32);
      else
        x = torch::from_blob(const_cast<int64_t*>(t->i64.data()), t->shape, torch::kInt64);
      inputs.emplace_back(x.to(impl_->device));
    } else if (const auto* i = std::get_if<int64_t>(&a)) {
      inputs.emplace_back(*i);
    } else {
      inputs.emplace_back(std::get<double>(a));
    }
  }
  torch::jit::IValue out;
  try {
    out = impl_->module.forward(inputs);
  } catch (const c10::Error& e) {
    throw DataError(fmt::format("model '{}' failed: {}", impl_->path, FirstLine(e.what_without_backtrace())));
  }
  if (!out.isTuple())
    throw DataError(fmt::format("model '{}' returned {} instead of a tuple of {} tensors", impl_->path,
                                out.tagKind(), num_outputs));
  const auto& elems = out.toTupleRef().elements();
  if (static_cast<int>(elems.size()) != num_outputs)
    throw DataError(fmt::format("model '{}' returned a tuple of {} values, expected {}", impl_->path, elems.size(),
                                num_outputs));
  std::vector<HostTensor> result(elems.size());
  for (size_t k = 0; k < elems.size(); ++k) {
    if (!elems[k].isTensor())
      throw DataError(fmt::format("model '{}': output {} is {}, expected a tensor", impl_->path, k, elems[k].tagKind()));
    torch::Tensor t = elems[k].toTensor().to(torch::kCPU).contiguous();
    HostTensor& h = result[k];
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
      throw DataError(fmt::format("model '{}': output {} has unsupported type {}", impl_->path, k,
                                  c10::toString(t.scalar_type())));
    }
  }
  return result;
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

void SetTorchThreads(int threads) {
  if (threads > 0 && at::get_num_threads() != threads) at::set_num_threads(threads);
}
int TorchThreads() { return at::get_num_threads(); }
bool CudaAvailable() { return torch::cuda::is_available(); }

}  // namespace dkvins::learned
