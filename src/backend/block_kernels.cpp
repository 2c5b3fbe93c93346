#include "backend/block_kernels.h"

#include "core/cpu_features.h"

#if defined(__GNUC__) && defined(__x86_64__)
#define DKVINS_HAS_AVX2_KERNELS 1
#include <immintrin.h>
#else
#define DKVINS_HAS_AVX2_KERNELS 0
#endif

namespace dkvins::backend::kernels {
namespace {

// Portable: the same expressions as Eigen's lazy products that the linearization used before.
void AddTwoRowTimes6Portable(double* out, const double* a0, const double* a1, double b0, double b1) {
  for (int k = 0; k < 6; ++k) out[k] += a0[k] * b0 + a1[k] * b1;
}

void AddTwoRowProduct6x6Portable(double* H, std::ptrdiff_t ld, const double* a0, const double* a1, const double* b0,
                                 const double* b1) {
  for (int l = 0; l < 6; ++l) AddTwoRowTimes6Portable(H + l * ld, a0, a1, b0[l], b1[l]);
}

void SubtractOuter6x6Portable(double* S, std::ptrdiff_t ld, const double* u, const double* v) {
  for (int l = 0; l < 6; ++l) {
    double* col = S + l * ld;
    for (int k = 0; k < 6; ++k) col[k] -= v[l] * u[k];
  }
}

#if DKVINS_HAS_AVX2_KERNELS
// Rows 0-3 in one 256-bit register and rows 4-5 in one 128-bit register; the Jacobian rows stay in
// registers across the six columns.
__attribute__((target("avx2"))) void AddTwoRowTimes6Avx2(double* out, const double* a0, const double* a1, double b0,
                                                         double b1) {
  const __m256d s0 = _mm256_set1_pd(b0), s1 = _mm256_set1_pd(b1);
  _mm256_storeu_pd(out, _mm256_add_pd(_mm256_loadu_pd(out), _mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(a0), s0),
                                                                         _mm256_mul_pd(_mm256_loadu_pd(a1), s1))));
  const __m128d t0 = _mm_set1_pd(b0), t1 = _mm_set1_pd(b1);
  _mm_storeu_pd(out + 4, _mm_add_pd(_mm_loadu_pd(out + 4),
                                    _mm_add_pd(_mm_mul_pd(_mm_loadu_pd(a0 + 4), t0), _mm_mul_pd(_mm_loadu_pd(a1 + 4), t1))));
}

__attribute__((target("avx2"))) void AddTwoRowProduct6x6Avx2(double* H, std::ptrdiff_t ld, const double* a0,
                                                             const double* a1, const double* b0, const double* b1) {
  const __m256d a0l = _mm256_loadu_pd(a0), a1l = _mm256_loadu_pd(a1);
  const __m128d a0h = _mm_loadu_pd(a0 + 4), a1h = _mm_loadu_pd(a1 + 4);
  for (int l = 0; l < 6; ++l) {
    double* col = H + l * ld;
    const __m256d s0 = _mm256_set1_pd(b0[l]), s1 = _mm256_set1_pd(b1[l]);
    _mm256_storeu_pd(col, _mm256_add_pd(_mm256_loadu_pd(col), _mm256_add_pd(_mm256_mul_pd(a0l, s0), _mm256_mul_pd(a1l, s1))));
    const __m128d t0 = _mm_set1_pd(b0[l]), t1 = _mm_set1_pd(b1[l]);
    _mm_storeu_pd(col + 4, _mm_add_pd(_mm_loadu_pd(col + 4), _mm_add_pd(_mm_mul_pd(a0h, t0), _mm_mul_pd(a1h, t1))));
  }
}

__attribute__((target("avx2"))) void SubtractOuter6x6Avx2(double* S, std::ptrdiff_t ld, const double* u,
                                                          const double* v) {
  const __m256d ul = _mm256_loadu_pd(u);
  const __m128d uh = _mm_loadu_pd(u + 4);
  for (int l = 0; l < 6; ++l) {
    double* col = S + l * ld;
    _mm256_storeu_pd(col, _mm256_sub_pd(_mm256_loadu_pd(col), _mm256_mul_pd(_mm256_set1_pd(v[l]), ul)));
    _mm_storeu_pd(col + 4, _mm_sub_pd(_mm_loadu_pd(col + 4), _mm_mul_pd(_mm_set1_pd(v[l]), uh)));
  }
}
#endif

struct Table {
  decltype(&AddTwoRowTimes6Portable) times6;
  decltype(&AddTwoRowProduct6x6Portable) product6x6;
  decltype(&SubtractOuter6x6Portable) outer6x6;
  bool avx2;
};

constexpr Table kPortable{AddTwoRowTimes6Portable, AddTwoRowProduct6x6Portable, SubtractOuter6x6Portable, false};

Table LoadTimeChoice() {
#if DKVINS_HAS_AVX2_KERNELS
  if (CpuHasAvx2()) return {AddTwoRowTimes6Avx2, AddTwoRowProduct6x6Avx2, SubtractOuter6x6Avx2, true};
#endif
  return kPortable;
}

Table& Active() {
  static Table table = LoadTimeChoice();
  return table;
}

}  // namespace

void AddTwoRowTimes6(double* out, const double* a0, const double* a1, double b0, double b1) {
  Active().times6(out, a0, a1, b0, b1);
}

void AddTwoRowProduct6x6(double* H, std::ptrdiff_t ld, const double* a0, const double* a1, const double* b0,
                         const double* b1) {
  Active().product6x6(H, ld, a0, a1, b0, b1);
}

void SubtractOuter6x6(double* S, std::ptrdiff_t ld, const double* u, const double* v) {
  Active().outer6x6(S, ld, u, v);
}

bool UsingAvx2() { return Active().avx2; }

void ForcePortable(bool portable) { Active() = portable ? kPortable : LoadTimeChoice(); }

}  // namespace dkvins::backend::kernels
