// The portable window loops of the pyramidal LK (lk_core_kernels.h): plain C++, any CPU.
#include "frontend/lk_core_kernels.h"

namespace dkvins::frontend::lk {
namespace {

// Fixed-point rounding: v / 2^bits to the nearest, halves up (OpenCV's CV_DESCALE).
inline int Descale(int v, int bits) { return (v + (1 << (bits - 1))) >> bits; }

}  // namespace

GradientSums ExtractPortable(const uint8_t* img, ptrdiff_t img_step, const int16_t* deriv, ptrdiff_t deriv_step,
                             const Weights& w, Window* t) {
  GradientSums s;
  for (int y = 0; y < t->win; ++y) {
    const uint8_t* p = img + y * img_step;
    const int16_t* d = deriv + y * deriv_step;
    int16_t* I = t->I + y * t->stride;
    int16_t* Ix = t->Ix + y * t->stride;
    int16_t* Iy = t->Iy + y * t->stride;
    for (int x = 0; x < t->win; ++x, d += 2) {
      I[x] = static_cast<int16_t>(
          Descale(p[x] * w.w00 + p[x + 1] * w.w01 + p[x + img_step] * w.w10 + p[x + img_step + 1] * w.w11,
                  kWeightBits - 5));
      const int ix = Descale(d[0] * w.w00 + d[2] * w.w01 + d[deriv_step] * w.w10 + d[deriv_step + 2] * w.w11,
                             kWeightBits);
      const int iy = Descale(d[1] * w.w00 + d[3] * w.w01 + d[deriv_step + 1] * w.w10 + d[deriv_step + 3] * w.w11,
                             kWeightBits);
      Ix[x] = static_cast<int16_t>(ix);
      Iy[x] = static_cast<int16_t>(iy);
      s.xx += ix * ix;
      s.xy += ix * iy;
      s.yy += iy * iy;
    }
    for (int x = t->win; x < t->stride; ++x) I[x] = Ix[x] = Iy[x] = 0;
  }
  return s;
}

MismatchSums MismatchPortable(const uint8_t* j, ptrdiff_t j_step, const Weights& w, const Window& t) {
  MismatchSums s;
  for (int y = 0; y < t.win; ++y) {
    const uint8_t* p = j + y * j_step;
    const int16_t* I = t.I + y * t.stride;
    const int16_t* Ix = t.Ix + y * t.stride;
    const int16_t* Iy = t.Iy + y * t.stride;
    for (int x = 0; x < t.win; ++x) {
      const int diff =
          Descale(p[x] * w.w00 + p[x + 1] * w.w01 + p[x + j_step] * w.w10 + p[x + j_step + 1] * w.w11,
                  kWeightBits - 5) -
          I[x];
      s.x += diff * Ix[x];
      s.y += diff * Iy[x];
    }
  }
  return s;
}

}  // namespace dkvins::frontend::lk
