#include "frontend/nn_matcher.h"

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstMap = Eigen::Map<const RowMatrix, 0, Eigen::OuterStride<>>;

ConstMap MapRows(const cv::Mat& m) {
  return ConstMap(m.ptr<float>(), m.rows, m.cols, Eigen::OuterStride<>(static_cast<Eigen::Index>(m.step1())));
}

void CheckFloat(const ExtractedFeatures& f, const char* which) {
  if (f.type != DescriptorType::kFloat || (f.size() > 0 && f.descriptors.type() != CV_32F))
    throw DataError(fmt::format("nn matcher: features {} must have float (CV_32F) descriptors", which));
  if (f.descriptors.rows != f.size())
    throw DataError(fmt::format("nn matcher: features {} have {} keypoints but {} descriptor rows", which, f.size(),
                                f.descriptors.rows));
}

}  // namespace

NnMatcher::NnMatcher(const NnMatcherOptions& options) : options_(options) {
  if (!(options.max_distance > 0.0) || !(options.ratio > 0.0 && options.ratio <= 1.0))
    throw ConfigError(fmt::format("nn matcher: need max_distance > 0 and ratio in (0, 1], got {} and {}",
                                  options.max_distance, options.ratio));
}

std::vector<cv::DMatch> NnMatcher::Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                         const cv::Mat& allowed) {
  CheckFloat(a, "a");
  CheckFloat(b, "b");
  const int n = a.size(), m = b.size();
  if (n == 0 || m == 0) return {};
  if (a.descriptors.cols != b.descriptors.cols)
    throw DataError(fmt::format("nn matcher: descriptor widths differ ({} vs {})", a.descriptors.cols,
                                b.descriptors.cols));
  if (!allowed.empty() && (allowed.type() != CV_8U || allowed.rows != n || allowed.cols != m))
    throw DataError(fmt::format("nn matcher: allowed must be CV_8U {}x{}, got type {} {}x{}", n, m, allowed.type(),
                                allowed.rows, allowed.cols));
  const ConstMap da = MapRows(a.descriptors), db = MapRows(b.descriptors);
  // Squared distances up to the per-row constant |a_i|^2: e_ij = |b_j|^2 - 2 a_i.b_j.
  RowMatrix e = (-2.0f * (da * db.transpose())).eval();
  e.rowwise() += db.rowwise().squaredNorm().transpose();
  const Eigen::VectorXf na = da.rowwise().squaredNorm();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  if (!allowed.empty())
    for (int i = 0; i < n; ++i) {
      const uint8_t* ok = allowed.ptr<uint8_t>(i);
      float* row = e.data() + static_cast<size_t>(i) * m;
      for (int j = 0; j < m; ++j)
        if (!ok[j]) row[j] = kInf;
    }
  // Best and second best per row (query), best per column (train).
  std::vector<int> best_j(n, -1);
  std::vector<float> best(n, kInf), second(n, kInf);
  std::vector<int> best_i(m, -1);
  std::vector<float> col_best(m, kInf);
  for (int i = 0; i < n; ++i) {
    const float* row = e.data() + static_cast<size_t>(i) * m;
    float b1 = kInf, b2 = kInf;
    int j1 = -1;
    for (int j = 0; j < m; ++j) {
      const float v = row[j];
      if (v < b1) {
        b2 = b1;
        b1 = v;
        j1 = j;
      } else if (v < b2) {
        b2 = v;
      }
      // Column minimum of the true squared distance (the row constant differs per row).
      const float d = v + na[i];
      if (d < col_best[j]) {
        col_best[j] = d;
        best_i[j] = i;
      }
    }
    best_j[i] = j1;
    best[i] = b1 + na[i];
    second[i] = b2 + na[i];
  }
  const double max_d2 = options_.max_distance * options_.max_distance;
  const double ratio2 = options_.ratio * options_.ratio;
  std::vector<cv::DMatch> out;
  for (int i = 0; i < n; ++i) {
    const int j = best_j[i];
    if (j < 0 || best_i[j] != i || !std::isfinite(best[i])) continue;
    const double d2 = std::max(0.0f, best[i]);
    if (d2 > max_d2) continue;
    if (options_.ratio < 1.0 && std::isfinite(second[i]) && !(d2 < ratio2 * std::max(0.0f, second[i]))) continue;
    out.emplace_back(i, j, static_cast<float>(std::sqrt(d2)));
  }
  return out;
}

}  // namespace dkvins::frontend
