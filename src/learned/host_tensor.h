// A tensor on the host in plain C++ (shape + contiguous row-major data), the currency between
// TorchModel and its callers so that no torch header leaks out of src/learned/*.cpp.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace dkvins::learned {

struct HostTensor {
  enum class Type { kFloat32, kInt64 };
  Type type = Type::kFloat32;
  std::vector<int64_t> shape;
  std::vector<float> f32;    // data when type == kFloat32
  std::vector<int64_t> i64;  // data when type == kInt64

  int64_t numel() const;
  int dim() const { return static_cast<int>(shape.size()); }
  std::string ShapeString() const;  // e.g. "[512, 64] float32"

  static HostTensor Float(std::vector<int64_t> shape, std::vector<float> data);
};

}  // namespace dkvins::learned
