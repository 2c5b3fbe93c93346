// Run-time CPU features, for the hand-vectorized kernels that pick their version at load time
// (backend/block_kernels.cpp, frontend/lk_core.cpp): one place that asks the CPU.
#pragma once

namespace dkvins {

// True on an x86-64 CPU with AVX2 (GCC or Clang builds); asked once.
inline bool CpuHasAvx2() {
#if defined(__GNUC__) && defined(__x86_64__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
#else
  return false;
#endif
}

}  // namespace dkvins
