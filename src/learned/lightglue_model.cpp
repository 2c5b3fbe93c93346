#include "learned/lightglue_model.h"

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::learned {
namespace {

HostTensor Points(const std::vector<cv::Point2f>& p) {
  std::vector<float> v(2 * p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    v[2 * i] = p[i].x;
    v[2 * i + 1] = p[i].y;
  }
  return HostTensor::Float({static_cast<int64_t>(p.size()), 2}, std::move(v));
}

HostTensor Rows(const cv::Mat& d) {
  cv::Mat c = d.isContinuous() ? d : d.clone();
  const float* p = c.ptr<float>();
  return HostTensor::Float({c.rows, c.cols}, std::vector<float>(p, p + c.total()));
}

}  // namespace

LightGlueModel::LightGlueModel(const std::string& path, const TorchModelOptions& options)
    : model_(std::make_unique<TorchModel>(
          path,
          std::vector<ArgKind>{ArgKind::kTensor, ArgKind::kTensor, ArgKind::kTensor, ArgKind::kTensor, ArgKind::kTensor,
                               ArgKind::kFloat, ArgKind::kFloat, ArgKind::kFloat},
          options)) {}

LightGlueModel::~LightGlueModel() = default;

const std::string& LightGlueModel::path() const { return model_->path(); }

LightGlueOutput LightGlueModel::Match(const std::vector<cv::Point2f>& kpts0, const std::vector<cv::Point2f>& kpts1,
                                      const cv::Mat& desc0, const cv::Mat& desc1, cv::Size image_size,
                                      const LightGlueParams& params) const {
  auto check = [&](const cv::Mat& d, size_t n, int which) {
    if (d.type() != CV_32F || d.rows != static_cast<int>(n))
      throw DataError(fmt::format("lightglue '{}': desc{} must be CV_32F with one row per keypoint ({}), got type {} "
                                  "rows {}",
                                  path(), which, n, d.type(), d.rows));
  };
  check(desc0, kpts0.size(), 0);
  check(desc1, kpts1.size(), 1);
  if (desc0.cols != desc1.cols)
    throw DataError(fmt::format("lightglue '{}': descriptor widths differ ({} vs {})", path(), desc0.cols, desc1.cols));
  if (image_size.width <= 0 || image_size.height <= 0)
    throw DataError(fmt::format("lightglue '{}': image size must be positive", path()));
  LightGlueOutput r;
  if (kpts0.empty() || kpts1.empty()) return r;
  auto out = model_->Forward({Points(kpts0), Points(kpts1), Rows(desc0), Rows(desc1),
                              HostTensor::Float({2}, {static_cast<float>(image_size.width),
                                                      static_cast<float>(image_size.height)}),
                              params.depth_confidence, params.width_confidence, params.filter_threshold},
                             3);
  const HostTensor& m = out[0];
  const HostTensor& s = out[1];
  const HostTensor& l = out[2];
  auto bad = [&](const std::string& what) {
    return DataError(fmt::format("lightglue '{}' broke the contract: {} (matches {}, scores {}, layers_used {})",
                                 path(), what, m.ShapeString(), s.ShapeString(), l.ShapeString()));
  };
  if (m.type != HostTensor::Type::kInt64 || m.dim() != 2 || m.shape[1] != 2) throw bad("matches must be [K,2] int64");
  const int64_t k = m.shape[0];
  if (s.type != HostTensor::Type::kFloat32 || s.dim() != 1 || s.shape[0] != k) throw bad("scores must be [K] float");
  if (l.type != HostTensor::Type::kInt64 || l.numel() != 1) throw bad("layers_used must be an int64 scalar");
  std::vector<char> used0(kpts0.size(), 0), used1(kpts1.size(), 0);
  r.matches.reserve(k);
  for (int64_t i = 0; i < k; ++i) {
    const int64_t a = m.i64[2 * i], b = m.i64[2 * i + 1];
    if (a < 0 || b < 0 || a >= static_cast<int64_t>(kpts0.size()) || b >= static_cast<int64_t>(kpts1.size()))
      throw bad(fmt::format("match {} = ({}, {}) out of range", i, a, b));
    if (used0[a] || used1[b]) throw bad(fmt::format("index used twice in match {} = ({}, {})", i, a, b));
    used0[a] = used1[b] = 1;
    r.matches.emplace_back(static_cast<int>(a), static_cast<int>(b));
  }
  r.scores = s.f32;
  r.layers_used = static_cast<int>(l.i64[0]);
  return r;
}

}  // namespace dkvins::learned
