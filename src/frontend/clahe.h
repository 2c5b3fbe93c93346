// Contrast-limited adaptive histogram equalisation (Zuiderveld, "Contrast Limited Adaptive
// Histogram Equalization", Graphics Gems IV, 1994) in integer arithmetic, with the tiling, clipping
// and interpolation conventions of cv::CLAHE, whose results it matches within one grey level.
// Why not cv::CLAHE: its float interpolation was a third of the KLT tracker's instructions
// (issue 14: 16 M per 752x480 image, this one ~6 M).
#pragma once
#include <cstdint>

#include <opencv2/core.hpp>

namespace dkvins::frontend {

class Clahe {
 public:
  // clip_limit: as cv::CLAHE (<= 0: no clipping); tiles_x, tiles_y >= 1.
  Clahe(double clip_limit, int tiles_x, int tiles_y);
  // src: CV_8UC1, at least tiles_x x tiles_y pixels. Returns a new buffer.
  cv::Mat Apply(const cv::Mat& src) const;

 private:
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

}  // namespace dkvins::frontend
