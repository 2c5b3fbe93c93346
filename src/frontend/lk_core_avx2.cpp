// The AVX2 window loops of the pyramidal LK (lk_core_kernels.h): 16 pixels of a window row per
// register, the bilinear sums as pmaddwd of (left, right) pixel pairs with (w00, w01) and
// (w10, w11), the products with the derivatives as pmaddwd too. Every sum is an exact integer
// (int32 within the bounds below, int64 across rows), so the results equal the portable loops'.
// Compiled for AVX2 by the pragma below only; lk_core.cpp calls these where the CPU has it.
#include "frontend/lk_core_kernels.h"

#if DKVINS_LK_AVX2
#include <immintrin.h>

// Everything below is AVX2 code: no header may follow (an inline function instantiated here would
// be AVX2 code that the linker could pick for the portable callers too).
#pragma GCC push_options
#pragma GCC target("avx2")

namespace dkvins::frontend::lk {
namespace {

// |pmaddwd| of (J - I) x derivative is at most 2 x 8160 x 4080 < 2^31 / 32, of derivative x
// derivative less: 32 of them fit an int32 lane before it is added into the int64 sums.
constexpr int kRowsPerFlush = 32;

// The int16 pairs (w_left, w_right) broadcast.
inline __m256i PairWeights(int left, int right) {
  return _mm256_set1_epi32(static_cast<int>((static_cast<unsigned>(right) << 16) | (left & 0xffff)));
}

// 16 pixels from p and their right neighbours as int16 pairs: lo = pixels 0-3 | 8-11, hi = 4-7 | 12-15.
inline void BytePairs(const uint8_t* p, __m256i* lo, __m256i* hi) {
  const __m256i a = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  const __m256i b = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1)));
  *lo = _mm256_unpacklo_epi16(a, b);
  *hi = _mm256_unpackhi_epi16(a, b);
}

// The bilinear intensities x 32 (rows top and bottom as BytePairs) of 16 pixels, in order.
inline __m256i Intensities(__m256i top_lo, __m256i top_hi, __m256i bot_lo, __m256i bot_hi, __m256i w0, __m256i w1) {
  const __m256i round = _mm256_set1_epi32(1 << (kWeightBits - 5 - 1));
  const __m256i lo = _mm256_add_epi32(_mm256_add_epi32(_mm256_madd_epi16(top_lo, w0), _mm256_madd_epi16(bot_lo, w1)), round);
  const __m256i hi = _mm256_add_epi32(_mm256_add_epi32(_mm256_madd_epi16(top_hi, w0), _mm256_madd_epi16(bot_hi, w1)), round);
  // packs works per 128-bit half: (0-3, 4-7 | 8-11, 12-15), the pixels' order.
  return _mm256_packs_epi32(_mm256_srai_epi32(lo, kWeightBits - 5), _mm256_srai_epi32(hi, kWeightBits - 5));
}

// 16 derivative pixels (dx, dy interleaved) from d with their right neighbours, as int16 pairs of
// the same component: q[0] = pixels 0-1 | 4-5, q[1] = 2-3 | 6-7, q[2] = 8-9 | 12-13, q[3] = 10-11 | 14-15.
inline void DerivPairs(const int16_t* d, __m256i q[4]) {
  const __m256i d0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d));
  const __m256i e0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + 2));
  const __m256i d1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + 16));
  const __m256i e1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + 18));
  q[0] = _mm256_unpacklo_epi16(d0, e0);
  q[1] = _mm256_unpackhi_epi16(d0, e0);
  q[2] = _mm256_unpacklo_epi16(d1, e1);
  q[3] = _mm256_unpackhi_epi16(d1, e1);
}

// One bilinear derivative vector (dx, dy of 4 pixels as int32) from top and bottom pairs.
inline __m256i BilinearDeriv(__m256i top, __m256i bot, __m256i w0, __m256i w1) {
  const __m256i round = _mm256_set1_epi32(1 << (kWeightBits - 1));
  const __m256i s = _mm256_add_epi32(_mm256_add_epi32(_mm256_madd_epi16(top, w0), _mm256_madd_epi16(bot, w1)), round);
  return _mm256_srai_epi32(s, kWeightBits);
}

// The low int16 of each int32 lane, sign-extended, of a and then b, as 16 int16 in lane order.
inline __m256i LowHalves(__m256i a, __m256i b) {
  const __m256i lo_a = _mm256_srai_epi32(_mm256_slli_epi32(a, 16), 16);
  const __m256i lo_b = _mm256_srai_epi32(_mm256_slli_epi32(b, 16), 16);
  return _mm256_permute4x64_epi64(_mm256_packs_epi32(lo_a, lo_b), 0xD8);  // (0-3, 8-11, 4-7, 12-15) reordered
}
inline __m256i HighHalves(__m256i a, __m256i b) {
  return _mm256_permute4x64_epi64(_mm256_packs_epi32(_mm256_srai_epi32(a, 16), _mm256_srai_epi32(b, 16)), 0xD8);
}

// The int32 lanes of v added into the four int64 lanes of *sum.
inline void Flush(__m256i* v, __m256i* sum) {
  *sum = _mm256_add_epi64(*sum, _mm256_cvtepi32_epi64(_mm256_castsi256_si128(*v)));
  *sum = _mm256_add_epi64(*sum, _mm256_cvtepi32_epi64(_mm256_extracti128_si256(*v, 1)));
  *v = _mm256_setzero_si256();
}

inline int64_t Total(__m256i sum) {
  alignas(32) int64_t v[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(v), sum);
  return (v[0] + v[1]) + (v[2] + v[3]);
}

// All ones in the first n (<= 16) int16 lanes.
inline __m256i LaneMask(int n) {
  alignas(32) static const int16_t kOnes[2 * kLanes] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,
                                                        -1, -1, -1, -1, -1, 0,  0,  0,  0,  0,  0,
                                                        0,  0,  0,  0,  0,  0,  0,  0,  0,  0};
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kOnes + kLanes - n));
}

}  // namespace

GradientSums ExtractAvx2(const uint8_t* img, ptrdiff_t img_step, const int16_t* deriv, ptrdiff_t deriv_step,
                         const Weights& w, Window* t) {
  const __m256i w0 = PairWeights(w.w00, w.w01), w1 = PairWeights(w.w10, w.w11);
  __m256i sxx = _mm256_setzero_si256(), sxy = sxx, syy = sxx;  // int64 totals
  for (int c = 0; c * kLanes < t->win; ++c) {
    const __m256i mask = LaneMask(t->win - c * kLanes < kLanes ? t->win - c * kLanes : kLanes);
    const uint8_t* p = img + c * kLanes;
    const int16_t* d = deriv + 2 * c * kLanes;
    __m256i top_lo, top_hi, top_d[4];
    BytePairs(p, &top_lo, &top_hi);
    DerivPairs(d, top_d);
    __m256i axx = _mm256_setzero_si256(), axy = axx, ayy = axx;  // int32 partial sums
    for (int y = 0; y < t->win; ++y) {
      __m256i bot_lo, bot_hi, bot_d[4];
      BytePairs(p + (y + 1) * img_step, &bot_lo, &bot_hi);
      DerivPairs(d + (y + 1) * deriv_step, bot_d);
      const size_t at = static_cast<size_t>(y) * t->stride + c * kLanes;
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(t->I + at), Intensities(top_lo, top_hi, bot_lo, bot_hi, w0, w1));
      // (dx, dy) of pixels 0-7 and 8-15 in order, then split into the planes.
      const __m256i p0 = _mm256_packs_epi32(BilinearDeriv(top_d[0], bot_d[0], w0, w1),
                                            BilinearDeriv(top_d[1], bot_d[1], w0, w1));
      const __m256i p1 = _mm256_packs_epi32(BilinearDeriv(top_d[2], bot_d[2], w0, w1),
                                            BilinearDeriv(top_d[3], bot_d[3], w0, w1));
      const __m256i ix = _mm256_and_si256(LowHalves(p0, p1), mask);
      const __m256i iy = _mm256_and_si256(HighHalves(p0, p1), mask);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(t->Ix + at), ix);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(t->Iy + at), iy);
      axx = _mm256_add_epi32(axx, _mm256_madd_epi16(ix, ix));
      axy = _mm256_add_epi32(axy, _mm256_madd_epi16(ix, iy));
      ayy = _mm256_add_epi32(ayy, _mm256_madd_epi16(iy, iy));
      if ((y + 1) % kRowsPerFlush == 0) {
        Flush(&axx, &sxx);
        Flush(&axy, &sxy);
        Flush(&ayy, &syy);
      }
      top_lo = bot_lo;
      top_hi = bot_hi;
      for (int k = 0; k < 4; ++k) top_d[k] = bot_d[k];
    }
    Flush(&axx, &sxx);
    Flush(&axy, &sxy);
    Flush(&ayy, &syy);
  }
  GradientSums s;
  s.xx = Total(sxx);
  s.xy = Total(sxy);
  s.yy = Total(syy);
  return s;
}

MismatchSums MismatchAvx2(const uint8_t* j, ptrdiff_t j_step, const Weights& w, const Window& t) {
  const __m256i w0 = PairWeights(w.w00, w.w01), w1 = PairWeights(w.w10, w.w11);
  __m256i sx = _mm256_setzero_si256(), sy = sx;  // int64 totals
  for (int c = 0; c * kLanes < t.win; ++c) {
    const uint8_t* p = j + c * kLanes;
    __m256i top_lo, top_hi;
    BytePairs(p, &top_lo, &top_hi);
    __m256i ax = _mm256_setzero_si256(), ay = ax;  // int32 partial sums
    for (int y = 0; y < t.win; ++y) {
      __m256i bot_lo, bot_hi;
      BytePairs(p + (y + 1) * j_step, &bot_lo, &bot_hi);
      const size_t at = static_cast<size_t>(y) * t.stride + c * kLanes;
      const __m256i diff = _mm256_sub_epi16(Intensities(top_lo, top_hi, bot_lo, bot_hi, w0, w1),
                                            _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t.I + at)));
      ax = _mm256_add_epi32(ax, _mm256_madd_epi16(diff, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t.Ix + at))));
      ay = _mm256_add_epi32(ay, _mm256_madd_epi16(diff, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t.Iy + at))));
      if ((y + 1) % kRowsPerFlush == 0) {
        Flush(&ax, &sx);
        Flush(&ay, &sy);
      }
      top_lo = bot_lo;
      top_hi = bot_hi;
    }
    Flush(&ax, &sx);
    Flush(&ay, &sy);
  }
  MismatchSums s;
  s.x = Total(sx);
  s.y = Total(sy);
  return s;
}

}  // namespace dkvins::frontend::lk

#pragma GCC pop_options
#endif  // DKVINS_LK_AVX2
