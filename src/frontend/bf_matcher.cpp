#include "frontend/bf_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/core/hal/hal.hpp>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

struct Nearest {
  int best = -1;
  float d1 = std::numeric_limits<float>::infinity();
  float d2 = std::numeric_limits<float>::infinity();
  void Offer(int j, float d) {
    if (d < d1 || (d == d1 && best >= 0 && j < best)) {
      d2 = d1;
      d1 = d;
      best = j;
    } else if (d < d2) {
      d2 = d;
    }
  }
};

}  // namespace

BruteForceMatcher::BruteForceMatcher(double ratio, bool cross_check, MatchNorm norm)
    : ratio_(ratio), cross_check_(cross_check), norm_(norm) {
  if (!(ratio > 0.0 && ratio <= 1.0)) throw ConfigError(fmt::format("BruteForceMatcher: ratio must be in (0, 1], got {}", ratio));
}

std::vector<cv::DMatch> BruteForceMatcher::Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                                 const cv::Mat& allowed) {
  const int na = a.descriptors.rows, nb = b.descriptors.rows;
  if (na != a.size() || nb != b.size())
    throw DataError(fmt::format("BruteForceMatcher: {} / {} descriptor rows for {} / {} keypoints", na, nb, a.size(),
                                b.size()));
  if (na == 0 || nb == 0) return {};
  if (a.descriptors.type() != b.descriptors.type() || a.descriptors.cols != b.descriptors.cols)
    throw DataError(fmt::format("BruteForceMatcher: descriptor types differ ({} x {} type {} vs {} x {} type {})",
                                na, a.descriptors.cols, a.descriptors.type(), nb, b.descriptors.cols,
                                b.descriptors.type()));
  if (!allowed.empty() && (allowed.type() != CV_8UC1 || allowed.rows != na || allowed.cols != nb))
    throw DataError(fmt::format("BruteForceMatcher: allowed mask is {}x{} type {}, expected {}x{} CV_8U",
                                allowed.rows, allowed.cols, allowed.type(), na, nb));
  MatchNorm norm = norm_;
  if (norm == MatchNorm::kAuto) norm = a.type == DescriptorType::kBinary ? MatchNorm::kHamming : MatchNorm::kL2;
  const bool binary = norm != MatchNorm::kL2;
  if (binary && a.descriptors.depth() != CV_8U)
    throw DataError("BruteForceMatcher: Hamming distance needs CV_8U descriptors");
  if (!binary && a.descriptors.depth() != CV_32F)
    throw DataError("BruteForceMatcher: L2 distance needs CV_32F descriptors");
  const cv::Mat da = a.descriptors.isContinuous() ? a.descriptors : a.descriptors.clone();
  const cv::Mat db = b.descriptors.isContinuous() ? b.descriptors : b.descriptors.clone();
  const int cols = da.cols;
  auto dist = [&](int i, int j) -> float {
    if (norm == MatchNorm::kHamming) return static_cast<float>(cv::hal::normHamming(da.ptr<uchar>(i), db.ptr<uchar>(j), cols));
    if (norm == MatchNorm::kHamming2)
      return static_cast<float>(cv::hal::normHamming(da.ptr<uchar>(i), db.ptr<uchar>(j), cols, 2));
    return std::sqrt(cv::hal::normL2Sqr_(da.ptr<float>(i), db.ptr<float>(j), cols));
  };

  std::vector<Nearest> fwd(na);
  std::vector<Nearest> bwd(cross_check_ ? nb : 0);
  for (int i = 0; i < na; ++i) {
    const uchar* ok = allowed.empty() ? nullptr : allowed.ptr<uchar>(i);
    for (int j = 0; j < nb; ++j) {
      if (ok != nullptr && ok[j] == 0) continue;
      const float d = dist(i, j);
      fwd[i].Offer(j, d);
      if (cross_check_) bwd[j].Offer(i, d);
    }
  }
  std::vector<cv::DMatch> cand;
  for (int i = 0; i < na; ++i) {
    const Nearest& n = fwd[i];
    if (n.best < 0) continue;
    if (ratio_ < 1.0 && std::isfinite(n.d2) && !(n.d1 < ratio_ * n.d2)) continue;
    if (cross_check_ && bwd[n.best].best != i) continue;
    cand.emplace_back(i, n.best, n.d1);
  }
  // Each train index at most once: the closest query wins (ties: lower query index).
  std::stable_sort(cand.begin(), cand.end(), [](const cv::DMatch& x, const cv::DMatch& y) { return x.distance < y.distance; });
  std::vector<char> used(nb, 0);
  std::vector<cv::DMatch> out;
  out.reserve(cand.size());
  for (const cv::DMatch& m : cand) {
    if (used[m.trainIdx]) continue;
    used[m.trainIdx] = 1;
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const cv::DMatch& x, const cv::DMatch& y) { return x.queryIdx < y.queryIdx; });
  return out;
}

}  // namespace dkvins::frontend
