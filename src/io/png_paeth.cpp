#include "io/png_paeth.h"

#include <cstdlib>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dkvins::io {
namespace {

// One Paeth pixel: |p - a| = |b - c|, |p - b| = |a - c|, |p - c| = |(b - c) + (a - c)|. The choice
// is made with masks, not branches (it depends on the image). Updates a and c for the next pixel.
inline uint8_t PaethStep(int raw, int b, int* a, int* c) {
  const int da = b - *c, db = *a - *c;
  const int pa = std::abs(da), pb = std::abs(db), pc = std::abs(da + db);
  const int take_b = -static_cast<int>(pb <= pc);                // all ones or zero
  const int take_a = -static_cast<int>((pa <= pb) & (pa <= pc));  // all ones or zero
  const int bc = (b & take_b) | (*c & ~take_b);
  const int prediction = (*a & take_a) | (bc & ~take_a);
  *a = (raw + prediction) & 0xff;
  *c = b;
  return static_cast<uint8_t>(*a);
}

// Four rows side by side in scalar code (each row's chain of ~10 cycles per pixel overlaps the others').
constexpr int kScalarRows = 4;
void UnfilterPaethScalarRows(const uint8_t* const* raw, const uint8_t* prior, uint8_t* const* out, int w) {
  int a[kScalarRows] = {}, c[kScalarRows] = {};
  for (int s = 0; s < w + kScalarRows - 1; ++s) {
    for (int r = 0; r < kScalarRows; ++r) {
      const int x = s - r;
      if (x < 0 || x >= w) continue;
      const uint8_t* up = r == 0 ? prior : out[r - 1];
      out[r][x] = PaethStep(raw[r][x], up[x], &a[r], &c[r]);
    }
  }
}

#if defined(__SSE2__)
constexpr int kSse2Rows = 16;  // one per byte lane

// Transposes a 16x16 byte block held as 16 rows: four rounds of interleaving register i with
// i + 8 each rotate the 8-bit (register, byte) index by one bit, so after four they are swapped.
inline void Transpose16x16(__m128i* t) {
  for (int round = 0; round < 4; ++round) {
    __m128i n[16];
    for (int i = 0; i < 8; ++i) {
      n[2 * i] = _mm_unpacklo_epi8(t[i], t[i + 8]);
      n[2 * i + 1] = _mm_unpackhi_epi8(t[i], t[i + 8]);
    }
    for (int i = 0; i < 16; ++i) t[i] = n[i];
  }
}

// raw + Paeth prediction in 16 unsigned byte lanes. |b - c| and |a - c| are max - min; |p - c| is
// their sum where b - c and a - c have the same sign (saturated at 255: it is only compared with
// the other two, each <= 255) and their difference otherwise.
inline __m128i PaethAdd(__m128i raw, __m128i a, __m128i b, __m128i c) {
  const __m128i max_bc = _mm_max_epu8(b, c), max_ac = _mm_max_epu8(a, c);
  const __m128i pa = _mm_sub_epi8(max_bc, _mm_min_epu8(b, c));
  const __m128i pb = _mm_sub_epi8(max_ac, _mm_min_epu8(a, c));
  const __m128i opposite = _mm_xor_si128(_mm_cmpeq_epi8(max_bc, b), _mm_cmpeq_epi8(max_ac, a));
  const __m128i min_ab = _mm_min_epu8(pa, pb);
  const __m128i sum = _mm_adds_epu8(pa, pb), diff = _mm_sub_epi8(_mm_max_epu8(pa, pb), min_ab);
  const __m128i pc = _mm_or_si128(_mm_andnot_si128(opposite, sum), _mm_and_si128(opposite, diff));
  const __m128i take_a = _mm_and_si128(_mm_cmpeq_epi8(min_ab, pa), _mm_cmpeq_epi8(_mm_min_epu8(pa, pc), pa));
  const __m128i take_b = _mm_cmpeq_epi8(_mm_min_epu8(pb, pc), pb);
  const __m128i bc = _mm_or_si128(_mm_and_si128(take_b, b), _mm_andnot_si128(take_b, c));
  const __m128i prediction = _mm_or_si128(_mm_and_si128(take_a, a), _mm_andnot_si128(take_a, bc));
  return _mm_add_epi8(raw, prediction);
}

// Lane r of the vector of step s is row r's pixel x = s - r. Its left pixel is the same lane one
// step earlier, its upper pixel lane r - 1 one step earlier (lane 0: prior[s]) and its upper left
// the upper vector of the step before. Lanes outside the row (x < 0) see zeros and stay zero, as
// PNG's pixels left of a row are; lanes past its end are never stored. The rows are copied into a
// skewed buffer (row r shifted right by r) so that 16x16 blocks of it transpose into 16 steps.
void UnfilterPaethSse2(const uint8_t* const* raw, const uint8_t* prior, uint8_t* const* out, int w,
                       std::vector<uint8_t>* scratch) {
  constexpr int R = kSse2Rows;
  const int steps = w + R - 1;
  const size_t pitch = static_cast<size_t>((steps + 15) / 16 * 16);
  scratch->resize(2 * R * pitch);
  uint8_t* skewed_in = scratch->data();
  uint8_t* skewed_out = skewed_in + R * pitch;
  for (int r = 0; r < R; ++r) {  // zeros before and after the row; skewed_out is written before it is read
    uint8_t* row = skewed_in + r * pitch;
    std::memset(row, 0, static_cast<size_t>(r));
    std::memcpy(row + r, raw[r], static_cast<size_t>(w));
    std::memset(row + r + w, 0, pitch - static_cast<size_t>(r + w));
  }
  __m128i left = _mm_setzero_si128(), previous_up = _mm_setzero_si128();
  for (size_t s0 = 0; s0 < pitch; s0 += 16) {
    __m128i t[16];
    for (int r = 0; r < R; ++r) t[r] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(skewed_in + r * pitch + s0));
    Transpose16x16(t);  // t[k]: lane r = row r's raw byte of step s0 + k
    for (int k = 0; k < 16; ++k) {
      const size_t s = s0 + k;
      const int above = s < static_cast<size_t>(w) ? prior[s] : 0;
      const __m128i up = _mm_or_si128(_mm_slli_si128(left, 1), _mm_cvtsi32_si128(above));
      left = PaethAdd(t[k], left, up, previous_up);
      previous_up = up;
      t[k] = left;
    }
    Transpose16x16(t);
    for (int r = 0; r < R; ++r) _mm_storeu_si128(reinterpret_cast<__m128i*>(skewed_out + r * pitch + s0), t[r]);
  }
  for (int r = 0; r < R; ++r) std::memcpy(out[r], skewed_out + r * pitch + r, static_cast<size_t>(w));
}
#endif

}  // namespace

void UnfilterPaethRow(const uint8_t* raw, const uint8_t* prior, uint8_t* out, int w) {
  int a = 0, c = 0;
  for (int x = 0; x < w; ++x) out[x] = PaethStep(raw[x], prior[x], &a, &c);
}

void UnfilterPaethRunScalar(const uint8_t* const* raw, const uint8_t* prior, uint8_t* const* out, int n, int w) {
  int r = 0;
  for (; r + kScalarRows <= n; r += kScalarRows) UnfilterPaethScalarRows(raw + r, r == 0 ? prior : out[r - 1], out + r, w);
  for (; r < n; ++r) UnfilterPaethRow(raw[r], r == 0 ? prior : out[r - 1], out[r], w);
}

void UnfilterPaethRun(const uint8_t* const* raw, const uint8_t* prior, uint8_t* const* out, int n, int w,
                      std::vector<uint8_t>* scratch) {
  int r = 0;
#if defined(__SSE2__)
  for (; r + kSse2Rows <= n; r += kSse2Rows) UnfilterPaethSse2(raw + r, r == 0 ? prior : out[r - 1], out + r, w, scratch);
#else
  (void)scratch;
#endif
  UnfilterPaethRunScalar(raw + r, r == 0 ? prior : out[r - 1], out + r, n - r, w);  // the rows left
}

}  // namespace dkvins::io
