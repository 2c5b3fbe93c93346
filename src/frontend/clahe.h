// Contrast-limited adaptive histogram equalisation (Zuiderveld, "Contrast Limited Adaptive
// Histogram Equalization", Graphics Gems IV, 1994) in integer arithmetic, with the tiling, clipping
// and interpolation conventions of cv::CLAHE, whose results it matches within one grey level.
// Why not cv::CLAHE: its float interpolation was a third of the KLT tracker's instructions
// (issue 14: 16 M per 752x480 image, the scalar blend here ~10 M, the SSE2 blend ~7.6 M with
// the histograms; callgrind, 200 frames of the bench's easy sequence). Both blends give the same
// bytes.
#pragma once
#include <cstddef>
#include <cstdint>

#include <opencv2/core.hpp>

namespace dkvins::frontend {

class Clahe {
 public:
  // clip_limit: as cv::CLAHE (<= 0: no clipping); tiles_x, tiles_y >= 1.
  Clahe(double clip_limit, int tiles_x, int tiles_y);
  // src: CV_8UC1, at least tiles_x x tiles_y pixels. Returns a new buffer.
  cv::Mat Apply(const cv::Mat& src) const;
  // The same result by the portable scalar blend (what builds without SSE2 run): exported so
  // that x86 tests check the SIMD blend against it.
  cv::Mat ApplyScalar(const cv::Mat& src) const;

 private:
  cv::Mat Equalize(const cv::Mat& src, bool simd) const;
  double clip_limit_;
  int tiles_x_, tiles_y_;
};

// floor((n + d/2) / d), for 0 <= n <= 256 d: Fast() by a multiply and a shift, exact while
// Exact() (d < 2^20); Slow() divides.
class RoundingDivider {
 public:
  explicit RoundingDivider(uint64_t d);
  bool Exact() const { return exact_; }
  uint64_t Fast(uint64_t n) const { return ((n + half_) * magic_) >> kShift; }
  uint64_t Slow(uint64_t n) const { return (n + half_) / d_; }
  uint64_t operator()(uint64_t n) const { return exact_ ? Fast(n) : Slow(n); }

 private:
  static constexpr int kShift = 48;
  uint64_t d_, half_, magic_;
  bool exact_;
};

// The SSE2 blend's division, floor(m[i] / d) for 0 <= m[i] < min(2^24, 2^15 d), 0 < d < 2^16, exported
// for its exhaustive test; false (q untouched) in builds without SSE2.
bool SimdFloorDivide(const int32_t* m, size_t count, int d, int32_t* q);

}  // namespace dkvins::frontend
