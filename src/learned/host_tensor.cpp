#include "learned/host_tensor.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace dkvins::learned {

int64_t HostTensor::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string HostTensor::ShapeString() const {
  return fmt::format("[{}] {}", fmt::join(shape, ", "), type == Type::kFloat32 ? "float32" : "int64");
}

HostTensor HostTensor::Float(std::vector<int64_t> shape, std::vector<float> data) {
  HostTensor t;
  t.type = Type::kFloat32;
  t.shape = std::move(shape);
  t.f32 = std::move(data);
  return t;
}

}  // namespace dkvins::learned
