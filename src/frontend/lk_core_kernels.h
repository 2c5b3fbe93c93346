// The window loops of lk_core.cpp (the pyramidal LK's hot part), one portable C++ set and one
// in AVX2 intrinsics (lk_core_avx2.cpp). Both compute the same integers: the results of a track
// do not depend on which ran.
#pragma once
#include <cstddef>
#include <cstdint>

namespace dkvins::frontend::lk {

constexpr int kLanes = 16;  // pixels per chunk of a window row: one AVX2 register of int16
constexpr int kWeightBits = 14;  // bilinear weights sum to 1 << 14 (OpenCV's W_BITS)

// Bilinear weights of a subpixel offset (top-left, top-right, bottom-left, bottom-right).
struct Weights {
  int w00, w01, w10, w11;
};

// The template of one point at one level: planar int16 rows of `stride` = kLanes x chunks. The
// lanes past `win` hold zero derivatives (their intensities are left unspecified), so they add
// nothing to any sum.
struct Window {
  int win = 0, stride = 0;
  int16_t* I = nullptr;   // intensity x 32 (kWeightBits - 5 bits of the bilinear sum kept)
  int16_t* Ix = nullptr;  // Scharr derivatives (x 32 of the unit gradient)
  int16_t* Iy = nullptr;
};

struct GradientSums {
  int64_t xx = 0, xy = 0, yy = 0;
};
struct MismatchSums {
  int64_t x = 0, y = 0;
};

// Samples the window whose top-left pixel is img (CV_8U) and deriv (interleaved dx, dy int16)
// with the weights w into *t; returns the sums of Ix^2, Ix Iy, Iy^2. Steps in elements; the
// pixels up to win (one past the window) right and below are read.
using ExtractFn = GradientSums (*)(const uint8_t* img, ptrdiff_t img_step, const int16_t* deriv,
                                   ptrdiff_t deriv_step, const Weights& w, Window* t);
// Sums of (J - I) Ix and (J - I) Iy over the window, J sampled from the top-left pixel j with w.
using MismatchFn = MismatchSums (*)(const uint8_t* j, ptrdiff_t j_step, const Weights& w, const Window& t);

GradientSums ExtractPortable(const uint8_t* img, ptrdiff_t img_step, const int16_t* deriv, ptrdiff_t deriv_step,
                             const Weights& w, Window* t);
MismatchSums MismatchPortable(const uint8_t* j, ptrdiff_t j_step, const Weights& w, const Window& t);

#if defined(__GNUC__) && defined(__x86_64__)
#define DKVINS_LK_AVX2 1
// The same with AVX2: whole chunks of kLanes pixels per row, so they read past the window, up to
// pixel kLanes x chunks (one past the last chunk) of rows 0..win. Only on CPUs with AVX2.
GradientSums ExtractAvx2(const uint8_t* img, ptrdiff_t img_step, const int16_t* deriv, ptrdiff_t deriv_step,
                         const Weights& w, Window* t);
MismatchSums MismatchAvx2(const uint8_t* j, ptrdiff_t j_step, const Weights& w, const Window& t);
#else
#define DKVINS_LK_AVX2 0
#endif

}  // namespace dkvins::frontend::lk
