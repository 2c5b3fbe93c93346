// The 6-wide accumulations of the window's Gauss-Newton sums (window_linearization.cpp): a pose
// block's J^T J, J^T r and Schur-complement updates, which are most of a linearization's
// arithmetic. Each has a portable version and, on x86-64 CPUs with AVX2, a 4-doubles-per-
// instruction one picked once at load time. Both compute every coefficient by the same IEEE
// operations in the same order (no fused multiply-add), so the results are identical to the bit.
#pragma once
#include <cstddef>

namespace dkvins::backend::kernels {

// out[k] += a0[k] b0 + a1[k] b1, k < 6.
void AddTwoRowTimes6(double* out, const double* a0, const double* a1, double b0, double b1);

// The 6x6 block at H (column-major, leading dimension ld): H(k, l) += a0[k] b0[l] + a1[k] b1[l],
// i.e. J_a^T J_b for two-row Jacobians with rows (a0, a1) and (b0, b1).
void AddTwoRowProduct6x6(double* H, std::ptrdiff_t ld, const double* a0, const double* a1, const double* b0,
                         const double* b1);

// The 6x6 block at S (column-major, leading dimension ld): S(k, l) -= v[l] u[k].
void SubtractOuter6x6(double* S, std::ptrdiff_t ld, const double* u, const double* v);

// Which implementation runs: true for AVX2 (only where the CPU has it). For tests.
bool UsingAvx2();
// Forces the portable implementation (true) or the load-time choice (false). For tests.
void ForcePortable(bool portable);

}  // namespace dkvins::backend::kernels
