#include "frontend/masked_corners.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <opencv2/imgproc.hpp>

#include "frontend/min_eigen_val.h"

namespace dkvins::frontend {
namespace {

// Calls f(x) for each x in [x0, x1) with m[x] != 0, in increasing x; 16 mask bytes at a time
// where SSE2 is available (ARM builds take the plain loop).
template <typename F>
void ForEachFree(const std::uint8_t* m, int x0, int x1, F&& f) {
  int x = x0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  for (; x + 16 <= x1; x += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(m + x));
    unsigned bits = ~static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, zero))) & 0xFFFFu;
    while (bits) {
      f(x + __builtin_ctz(bits));
      bits &= bits - 1;
    }
  }
#endif
  for (; x < x1; ++x)
    if (m[x]) f(x);
}

struct Candidate {
  float score;
  int index;  // y * cols + x: OpenCV breaks ties by the score's address, the later one first
};

}  // namespace

std::vector<cv::Point2f> GoodFeaturesInMask(const cv::Mat& img, const cv::Mat& mask_in, int max_corners,
                                            double quality_level, double min_distance, double* scored_fraction) {
  CV_Assert(img.type() == CV_8UC1);
  std::vector<cv::Point2f> corners;
  if (img.empty()) return corners;
  cv::Mat mask = mask_in;
  if (mask.empty()) mask = cv::Mat(img.size(), CV_8UC1, cv::Scalar(255));
  CV_Assert(mask.type() == CV_8UC1 && mask.size() == img.size());
  // Scores where the NMS reads them: the free pixels and their 8 neighbours.
  cv::Mat need;
  cv::dilate(mask, need, cv::Mat());
  if (scored_fraction) *scored_fraction = cv::countNonZero(need) / static_cast<double>(need.total());
  const cv::Mat eig = MinEigenValWhere(img, need);
  const int w = img.cols, h = img.rows;

  // The best free score (cv::minMaxLoc with the mask; 0 when nothing is free).
  bool any_free = false;
  float best = 0.0f;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const float* e = eig.ptr<float>(y);
    ForEachFree(m, 0, w, [&](int x) {
      if (!any_free || e[x] > best) best = e[x];
      any_free = true;
    });
  }
  // cv::threshold(THRESH_TOZERO) compares in float.
  const float thresh = static_cast<float>(static_cast<double>(best) * quality_level);
  auto kept = [thresh](float v) { return v > thresh ? v : 0.0f; };

  // Local maxima of the thresholded score (cv::dilate, 3x3) at free pixels off the image edge.
  std::vector<Candidate> cand;
  const size_t stride = eig.step1();
  for (int y = 1; y < h - 1; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const float* e = eig.ptr<float>(y);
    ForEachFree(m, 1, w - 1, [&](int x) {
      const float v = kept(e[x]);
      if (v == 0.0f) return;
      // A local maximum of the thresholded scores over 3x3 (cv::dilate): no neighbour above v.
      const float* up = e - stride;
      const float* dn = e + stride;
      if (kept(up[x - 1]) > v || kept(up[x]) > v || kept(up[x + 1]) > v || kept(e[x - 1]) > v ||
          kept(e[x + 1]) > v || kept(dn[x - 1]) > v || kept(dn[x]) > v || kept(dn[x + 1]) > v)
        return;
      cand.push_back({v, y * w + x});
    });
  }
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return a.score != b.score ? a.score > b.score : a.index > b.index;
  });

  const size_t limit = max_corners > 0 ? static_cast<size_t>(max_corners) : cand.size();
  if (min_distance < 1.0) {
    for (size_t i = 0; i < cand.size() && corners.size() < limit; ++i)
      corners.emplace_back(static_cast<float>(cand[i].index % w), static_cast<float>(cand[i].index / w));
    return corners;
  }
  // Greedy min-distance selection on a grid of cvRound(min_distance) cells, as OpenCV does it
  // (same float distance, strict comparison).
  const int cell = cvRound(min_distance);
  const int gw = (w + cell - 1) / cell, gh = (h + cell - 1) / cell;
  const double d2 = min_distance * min_distance;
  std::vector<std::vector<cv::Point2f>> grid(static_cast<size_t>(gw) * gh);
  for (size_t i = 0; i < cand.size() && corners.size() < limit; ++i) {
    const int x = cand[i].index % w, y = cand[i].index / w;
    const int cx = x / cell, cy = y / cell;
    bool good = true;
    for (int yy = std::max(0, cy - 1); good && yy <= std::min(gh - 1, cy + 1); ++yy)
      for (int xx = std::max(0, cx - 1); good && xx <= std::min(gw - 1, cx + 1); ++xx)
        for (const cv::Point2f& q : grid[static_cast<size_t>(yy) * gw + xx]) {
          const float dx = x - q.x, dy = y - q.y;
          if (dx * dx + dy * dy < d2) {
            good = false;
            break;
          }
        }
    if (!good) continue;
    const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
    grid[static_cast<size_t>(cy) * gw + cx].push_back(p);
    corners.push_back(p);
  }
  return corners;
}

}  // namespace dkvins::frontend
