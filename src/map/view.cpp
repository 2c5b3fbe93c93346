#include "map/view.h"

namespace dkvins::map {

bool ProjectPoint(const View& view, const Vec3& p_C, Vec2* uv, Mat23* J, std::array<Mat23, 3>* dJ) {
  if (view.camera == nullptr) {
    const Pinhole& k = view.pinhole;
    const double x = p_C.x(), y = p_C.y(), z = p_C.z();
    if (z <= 0) return false;
    const double iz = 1.0 / z, iz2 = iz * iz, iz3 = iz2 * iz;
    *uv = Vec2(k.fx * x * iz + k.cx, k.fy * y * iz + k.cy);
    *J << k.fx * iz, 0, -k.fx * x * iz2, 0, k.fy * iz, -k.fy * y * iz2;
    if (dJ) {
      (*dJ)[0] << 0, 0, -k.fx * iz2, 0, 0, 0;
      (*dJ)[1] << 0, 0, 0, 0, 0, -k.fy * iz2;
      (*dJ)[2] << -k.fx * iz2, 0, 2 * k.fx * x * iz3, 0, -k.fy * iz2, 2 * k.fy * y * iz3;
    }
    return true;
  }
  if (!view.camera->Project(p_C, uv, J)) return false;
  if (dJ) {
    const double h = 1e-5 * std::max(1e-3, p_C.norm());
    for (int k = 0; k < 3; ++k) {
      Vec3 a = p_C, b = p_C;
      a[k] += h;
      b[k] -= h;
      Vec2 ua, ub;
      Mat23 Ja, Jb;
      if (!view.camera->Project(a, &ua, &Ja) || !view.camera->Project(b, &ub, &Jb)) {
        (*dJ)[k].setZero();
        continue;
      }
      (*dJ)[k] = (Ja - Jb) / (2 * h);
    }
  }
  return true;
}

}  // namespace dkvins::map
