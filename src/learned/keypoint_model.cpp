#include "learned/keypoint_model.h"

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::learned {

HostTensor GrayToTensor(const cv::Mat& gray) {
  HostTensor t;
  t.shape = {1, 1, gray.rows, gray.cols};
  t.f32.resize(static_cast<size_t>(gray.rows) * gray.cols);
  for (int r = 0; r < gray.rows; ++r) {
    const uint8_t* src = gray.ptr<uint8_t>(r);
    float* dst = t.f32.data() + static_cast<size_t>(r) * gray.cols;
    for (int c = 0; c < gray.cols; ++c) dst[c] = static_cast<float>(src[c]) / 255.0f;  // as numpy does (a * (1/255) differs in the last bit)
  }
  return t;
}

KeypointModel::KeypointModel(const std::string& path, const TorchModelOptions& options)
    : model_(std::make_unique<TorchModel>(path, std::vector<ArgKind>{ArgKind::kTensor, ArgKind::kInt, ArgKind::kFloat},
                                          options)) {}

KeypointModel::~KeypointModel() = default;

const std::string& KeypointModel::path() const { return model_->path(); }

KeypointOutput KeypointModel::Detect(const cv::Mat& gray, int top_k, double score_threshold) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw DataError(fmt::format("keypoint model '{}': expected a non-empty 8-bit gray image, got type {} size {}x{}",
                                path(), gray.type(), gray.cols, gray.rows));
  if (top_k < 1) throw DataError(fmt::format("keypoint model '{}': top_k must be >= 1, got {}", path(), top_k));
  auto out = model_->Forward({GrayToTensor(gray), static_cast<int64_t>(top_k), score_threshold}, 4);
  const HostTensor& k = out[0];
  const HostTensor& s = out[1];
  const HostTensor& d = out[2];
  const HostTensor& m = out[3];
  auto bad = [&](const std::string& what) {
    return DataError(fmt::format("keypoint model '{}' broke the contract: {} (keypoints {}, scores {}, descriptors "
                                 "{}, score_map {})",
                                 path(), what, k.ShapeString(), s.ShapeString(), d.ShapeString(), m.ShapeString()));
  };
  for (const HostTensor* t : {&k, &s, &d, &m})
    if (t->type != HostTensor::Type::kFloat32) throw bad("outputs must be floating point");
  if (k.dim() != 2 || k.shape[1] != 2) throw bad("keypoints must be [N,2]");
  const int64_t n = k.shape[0];
  if (n > top_k) throw bad(fmt::format("N = {} > top_k = {}", n, top_k));
  if (s.dim() != 1 || s.shape[0] != n) throw bad("scores must be [N]");
  if (d.dim() != 2 || d.shape[0] != n || (n > 0 && d.shape[1] < 1)) throw bad("descriptors must be [N,D]");
  if (m.dim() != 4 || m.shape[0] != 1 || m.shape[1] != 1 || m.shape[2] != gray.rows || m.shape[3] != gray.cols)
    throw bad(fmt::format("score_map must be [1,1,{},{}]", gray.rows, gray.cols));

  KeypointOutput r;
  r.keypoints.resize(n);
  for (int64_t i = 0; i < n; ++i) r.keypoints[i] = {k.f32[2 * i], k.f32[2 * i + 1]};
  r.scores = s.f32;
  const int dim = static_cast<int>(d.shape[1]);
  r.descriptors = cv::Mat(static_cast<int>(n), dim, CV_32F);
  if (n > 0) std::copy(d.f32.begin(), d.f32.end(), r.descriptors.ptr<float>());
  r.score_map = cv::Mat(gray.rows, gray.cols, CV_32F);
  std::copy(m.f32.begin(), m.f32.end(), r.score_map.ptr<float>());
  return r;
}

}  // namespace dkvins::learned
