#include "frontend/clahe.h"

#include <algorithm>
#include <array>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

#if defined(__SSE2__)
// 32-bit products of 16-bit lanes (a, b < 2^16), low and high four.
inline void Mul32(__m128i a, __m128i b, __m128i* lo, __m128i* hi) {
  const __m128i l = _mm_mullo_epi16(a, b), h = _mm_mulhi_epu16(a, b);
  *lo = _mm_unpacklo_epi16(l, h);
  *hi = _mm_unpackhi_epi16(l, h);
}

// floor(m / d) in four 32-bit lanes, 0 <= m < min(2^24, 2^15 d), 0 < d < 2^16 (the quotient is
// multiplied back in 16-bit lanes): the float estimate is off by
// at most one either way (the rounding of 1/d and of the product), so one integer step fixes it.
class FloorDivider {
 public:
  explicit FloorDivider(int d)
      : d16_(_mm_set1_epi16(static_cast<short>(d))), d_minus_1_(_mm_set1_epi32(d - 1)),
        inv_d_(_mm_set1_ps(1.0f / static_cast<float>(d))) {}
  __m128i operator()(__m128i m) const {
    const __m128i zero = _mm_setzero_si128();
    __m128i q = _mm_cvttps_epi32(_mm_mul_ps(_mm_cvtepi32_ps(m), inv_d_));
    __m128i qd, unused;
    Mul32(_mm_packs_epi32(q, zero), d16_, &qd, &unused);
    const __m128i r = _mm_sub_epi32(m, qd);
    q = _mm_add_epi32(q, _mm_cmplt_epi32(r, zero));         // r < 0: one less
    return _mm_sub_epi32(q, _mm_cmpgt_epi32(r, d_minus_1_));  // r >= d: one more
  }

 private:
  __m128i d16_, d_minus_1_;
  __m128 inv_d_;
};

// The blend of Blend() for 8 pixels at a time in SSE2 lanes, with the same integers: per pixel
// n = (dx - wx) (top_l wy_top + bottom_l wy) + wx (top_r wy_top + bottom_r wy), and
// floor((n + d/2) / d) with d = dx dy. The two maps of a tile column are packed per band of rows
// into one 16-bit word per grey level (top | bottom << 8), gathered by word inserts (SSE2 has no
// gather), and the division is a float estimate corrected by one step to the exact quotient.
// Needs dx, dy <= 256 (blends below 2^16 per direction) and d < 2^16; else false.
bool BlendSse2(const cv::Mat& src, const std::vector<uint8_t>& luts, int tw, int th, int tiles_x, int tiles_y,
               cv::Mat* dst) {
  const int dx = 2 * tw, dy = 2 * th;
  if (dx > 256 || dy > 256 || dx * dy >= 65536) return false;
  const int d = dx * dy, half = d / 2;
  const std::vector<Span> columns = Spans(src.cols, tw, tiles_x);
  std::vector<uint16_t> packed(static_cast<size_t>(tiles_x) * kBins);
  uint16_t* pack = packed.data();
  const __m128i ramp = _mm_setr_epi16(0, 2, 4, 6, 8, 10, 12, 14), low_byte = _mm_set1_epi16(0xff);
  const __m128i half32 = _mm_set1_epi32(half), zero = _mm_setzero_si128();
  const FloorDivider divide(d);
  for (const Span& rows : Spans(src.rows, th, tiles_y)) {
    const uint8_t* top = &luts[static_cast<size_t>(rows.lower) * tiles_x * kBins];
    const uint8_t* bottom = &luts[static_cast<size_t>(rows.upper) * tiles_x * kBins];
    for (size_t k = 0; k < packed.size(); ++k) pack[k] = static_cast<uint16_t>(top[k] | (bottom[k] << 8));
    for (int y = rows.begin; y < rows.end; ++y) {
      const int wy = rows.weight + 2 * (y - rows.begin);
      const __m128i wy_v = _mm_set1_epi16(static_cast<short>(wy)), wy_top_v = _mm_set1_epi16(static_cast<short>(dy - wy));
      const uint8_t* in = src.ptr<uint8_t>(y);
      uint8_t* out = dst->ptr<uint8_t>(y);
      for (const Span& c : columns) {
        const uint16_t* left = pack + static_cast<size_t>(c.lower) * kBins;
        const uint16_t* right = pack + static_cast<size_t>(c.upper) * kBins;
        int x = c.begin, wx = c.weight;
        for (; x + 8 <= c.end; x += 8, wx += 16) {
          const uint8_t* v = in + x;
          __m128i l = zero, r = zero;
#define DKVINS_CLAHE_GATHER(i)                \
  l = _mm_insert_epi16(l, left[v[i]], i);    \
  r = _mm_insert_epi16(r, right[v[i]], i);
          DKVINS_CLAHE_GATHER(0) DKVINS_CLAHE_GATHER(1) DKVINS_CLAHE_GATHER(2) DKVINS_CLAHE_GATHER(3)
          DKVINS_CLAHE_GATHER(4) DKVINS_CLAHE_GATHER(5) DKVINS_CLAHE_GATHER(6) DKVINS_CLAHE_GATHER(7)
#undef DKVINS_CLAHE_GATHER
          // Vertical blends (< 2^16: 255 dy), then the horizontal one in 32 bits.
          const __m128i a = _mm_add_epi16(_mm_mullo_epi16(_mm_and_si128(l, low_byte), wy_top_v),
                                          _mm_mullo_epi16(_mm_srli_epi16(l, 8), wy_v));
          const __m128i b = _mm_add_epi16(_mm_mullo_epi16(_mm_and_si128(r, low_byte), wy_top_v),
                                          _mm_mullo_epi16(_mm_srli_epi16(r, 8), wy_v));
          const __m128i wx_v = _mm_add_epi16(_mm_set1_epi16(static_cast<short>(wx)), ramp);
          const __m128i wl_v = _mm_sub_epi16(_mm_set1_epi16(static_cast<short>(dx)), wx_v);
          __m128i a_lo, a_hi, b_lo, b_hi;
          Mul32(a, wl_v, &a_lo, &a_hi);
          Mul32(b, wx_v, &b_lo, &b_hi);
          const __m128i q_lo = divide(_mm_add_epi32(_mm_add_epi32(a_lo, b_lo), half32));
          const __m128i q_hi = divide(_mm_add_epi32(_mm_add_epi32(a_hi, b_hi), half32));
          _mm_storel_epi64(reinterpret_cast<__m128i*>(out + x),
                           _mm_packus_epi16(_mm_packs_epi32(q_lo, q_hi), zero));
        }
        for (; x < c.end; ++x, wx += 2) {
          const int l = left[in[x]], r = right[in[x]];
          const int a = (l & 0xff) * (dy - wy) + (l >> 8) * wy, b = (r & 0xff) * (dy - wy) + (r >> 8) * wy;
          out[x] = static_cast<uint8_t>(((dx - wx) * a + wx * b + half) / d);
        }
      }
    }
  }
  return true;
}
#endif

}  // namespace

bool SimdFloorDivide(const int32_t* m, size_t count, int d, int32_t* q) {
#if defined(__SSE2__)
  const FloorDivider divide(d);
  size_t i = 0;
  for (; i + 4 <= count; i += 4)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(q + i),
                     divide(_mm_loadu_si128(reinterpret_cast<const __m128i*>(m + i))));
  for (; i < count; ++i) q[i] = m[i] / d;
  return true;
#else
  (void)m, (void)count, (void)d, (void)q;
  return false;
#endif
}

RoundingDivider::RoundingDivider(uint64_t d) : d_(d), half_(d / 2), exact_(d > 0 && d < (uint64_t{1} << 20)) {
  // magic = ceil(2^48 / d); floor(n magic / 2^48) = floor(n / d) while n d < 2^48 (n <= 256 d + d/2).
  magic_ = exact_ ? ((uint64_t{1} << kShift) + d - 1) / d : 0;
}

Clahe::Clahe(double clip_limit, int tiles_x, int tiles_y)
    : clip_limit_(clip_limit), tiles_x_(tiles_x), tiles_y_(tiles_y) {
  if (tiles_x < 1 || tiles_y < 1) throw ConfigError(fmt::format("Clahe: tiles {}x{} (must be >= 1)", tiles_x, tiles_y));
}

cv::Mat Clahe::Apply(const cv::Mat& src) const { return Equalize(src, true); }

cv::Mat Clahe::ApplyScalar(const cv::Mat& src) const { return Equalize(src, false); }

cv::Mat Clahe::Equalize(const cv::Mat& src, bool simd) const {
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

  cv::Mat dst(src.size(), CV_8UC1);
#if defined(__SSE2__)
  if (simd && BlendSse2(src, luts, tw, th, tiles_x_, tiles_y_, &dst)) return dst;
#else
  (void)simd;
#endif
  const RoundingDivider divide(4 * static_cast<uint64_t>(tw) * static_cast<uint64_t>(th));
  // The multiply-and-shift division is exact for tiles below 2^18 pixels: every camera's.
  if (divide.Exact())
    Blend<true>(src, luts, tw, th, tiles_x_, tiles_y_, divide, &dst);
  else
    Blend<false>(src, luts, tw, th, tiles_x_, tiles_y_, divide, &dst);
  return dst;
}

}  // namespace dkvins::frontend
