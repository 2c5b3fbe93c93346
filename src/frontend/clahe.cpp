#include "frontend/clahe.h"

#include <algorithm>
#include <array>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

constexpr int kBins = 256;

// Clipped, redistributed histogram of one tile turned into its equalising map (cv::CLAHE's
// order: clip at clip, spread the excess evenly, the remainder one count per residual step).
void TileLut(const cv::Mat& tile, int clip, uint8_t* lut) {
  std::array<int, kBins> hist{};
  for (int y = 0; y < tile.rows; ++y) {
    const uint8_t* row = tile.ptr<uint8_t>(y);
    for (int x = 0; x < tile.cols; ++x) ++hist[row[x]];
  }
  if (clip > 0) {
    int excess = 0;
    for (int& h : hist)
      if (h > clip) {
        excess += h - clip;
        h = clip;
      }
    const int batch = excess / kBins;
    int residual = excess - batch * kBins;
    for (int& h : hist) h += batch;
    if (residual != 0) {
      const int step = std::max(kBins / residual, 1);
      for (int i = 0; i < kBins && residual > 0; i += step, --residual) ++hist[i];
    }
  }
  const int64_t area = static_cast<int64_t>(tile.rows) * tile.cols;
  int64_t sum = 0;
  for (int i = 0; i < kBins; ++i) {
    sum += hist[i];
    lut[i] = static_cast<uint8_t>(std::min<int64_t>(255, (2 * 255 * sum + area) / (2 * area)));
  }
}

// Pixels i in [begin, end) lie between the centres of tiles `lower` and `upper` (clamped to the
// image's tiles); the upper tile's weight is (weight + 2 (i - begin)) / (2 size). This is
// cv::CLAHE's i / size - 0.5 as the exact fraction (2 i - size) / (2 size).
struct Span {
  int begin, end, lower, upper, weight;
};
std::vector<Span> Spans(int n, int size, int tiles) {
  std::vector<Span> spans;
  const int den = 2 * size;
  for (int i = 0; i < n; ++i) {
    const int num = 2 * i - size;
    const int lower = num >= 0 ? num / den : -((-num + den - 1) / den);
    if (spans.empty() || spans.back().lower != std::max(lower, 0) || spans.back().upper != std::min(lower + 1, tiles - 1))
      spans.push_back({i, i, std::max(lower, 0), std::min(lower + 1, tiles - 1), num - lower * den});
    spans.back().end = i + 1;
  }
  return spans;
}

// Bilinear blend of the four nearest tiles' maps, in integers over (2 tw)(2 th). Per band of rows
// the upper and lower tiles' maps are packed into one 64-bit word per grey level, so that one
// multiply-add blends both horizontally (each half stays below 2^32).
template <bool kExactDivider>
void Blend(const cv::Mat& src, const std::vector<uint8_t>& luts, int tw, int th, int tiles_x, int tiles_y,
           const RoundingDivider& divide, cv::Mat* dst) {
  const uint64_t dx = 2 * static_cast<uint64_t>(tw), dy = 2 * static_cast<uint64_t>(th);
  const std::vector<Span> columns = Spans(src.cols, tw, tiles_x);
  std::vector<uint64_t> packed(static_cast<size_t>(tiles_x) * kBins);
  // Locals, not members: the byte stores below may alias anything, which would make the compiler
  // reload every pointer and bound from memory on each pixel.
  const RoundingDivider div = divide;
  uint64_t* pack = packed.data();
  for (const Span& rows : Spans(src.rows, th, tiles_y)) {
    const uint8_t* top = &luts[static_cast<size_t>(rows.lower) * tiles_x * kBins];
    const uint8_t* bottom = &luts[static_cast<size_t>(rows.upper) * tiles_x * kBins];
    for (size_t k = 0; k < packed.size(); ++k) pack[k] = top[k] | (static_cast<uint64_t>(bottom[k]) << 32);
    for (int y = rows.begin; y < rows.end; ++y) {
      const uint64_t wy = static_cast<uint64_t>(rows.weight + 2 * (y - rows.begin)), wy_top = dy - wy;
      const uint8_t* in = src.ptr<uint8_t>(y);
      uint8_t* out = dst->ptr<uint8_t>(y);
      for (const Span& c : columns) {
        const uint64_t* left = pack + static_cast<size_t>(c.lower) * kBins;
        const uint64_t* right = pack + static_cast<size_t>(c.upper) * kBins;
        uint64_t wx = static_cast<uint64_t>(c.weight);
        const int end = c.end;
        for (int x = c.begin; x < end; ++x, wx += 2) {
          const int v = in[x];
          const uint64_t both = left[v] * (dx - wx) + right[v] * wx;  // top | bottom << 32
          const uint64_t n = (both & 0xffffffffu) * wy_top + (both >> 32) * wy;
          out[x] = static_cast<uint8_t>(kExactDivider ? div.Fast(n) : div.Slow(n));
        }
      }
    }
  }
}

}  // namespace

RoundingDivider::RoundingDivider(uint64_t d) : d_(d), half_(d / 2), exact_(d > 0 && d < (uint64_t{1} << 20)) {
  // magic = ceil(2^48 / d); floor(n magic / 2^48) = floor(n / d) while n d < 2^48 (n <= 256 d + d/2).
  magic_ = exact_ ? ((uint64_t{1} << kShift) + d - 1) / d : 0;
}

Clahe::Clahe(double clip_limit, int tiles_x, int tiles_y)
    : clip_limit_(clip_limit), tiles_x_(tiles_x), tiles_y_(tiles_y) {
  if (tiles_x < 1 || tiles_y < 1) throw ConfigError(fmt::format("Clahe: tiles {}x{} (must be >= 1)", tiles_x, tiles_y));
}

cv::Mat Clahe::Apply(const cv::Mat& src) const {
  if (src.type() != CV_8UC1 || src.cols < tiles_x_ || src.rows < tiles_y_)
    throw DataError(fmt::format("Clahe: image {}x{} of OpenCV type {} (need 8-bit gray, at least {}x{})", src.cols,
                                src.rows, src.type(), tiles_x_, tiles_y_));
  // As cv::CLAHE: an image that the tiles do not divide gets its histograms from a reflect-101
  // extension by tiles - (size % tiles) in both directions (also where one of them divides).
  cv::Mat ext = src;
  if (src.cols % tiles_x_ != 0 || src.rows % tiles_y_ != 0)
    cv::copyMakeBorder(src, ext, 0, tiles_y_ - src.rows % tiles_y_, 0, tiles_x_ - src.cols % tiles_x_,
                       cv::BORDER_REFLECT_101);
  const int tw = ext.cols / tiles_x_, th = ext.rows / tiles_y_;
  const int clip = clip_limit_ > 0.0 ? std::max(1, static_cast<int>(clip_limit_ * tw * th / kBins)) : 0;

  std::vector<uint8_t> luts(static_cast<size_t>(tiles_x_) * tiles_y_ * kBins);
  for (int ty = 0; ty < tiles_y_; ++ty)
    for (int tx = 0; tx < tiles_x_; ++tx)
      TileLut(ext(cv::Rect(tx * tw, ty * th, tw, th)), clip, &luts[(static_cast<size_t>(ty) * tiles_x_ + tx) * kBins]);

  const RoundingDivider divide(4 * static_cast<uint64_t>(tw) * static_cast<uint64_t>(th));
  cv::Mat dst(src.size(), CV_8UC1);
  // The multiply-and-shift division is exact for tiles below 2^18 pixels: every camera's.
  if (divide.Exact())
    Blend<true>(src, luts, tw, th, tiles_x_, tiles_y_, divide, &dst);
  else
    Blend<false>(src, luts, tw, th, tiles_x_, tiles_y_, divide, &dst);
  return dst;
}

}  // namespace dkvins::frontend
