#include "map/gaussian_set.h"

namespace dkvins::map {

Gaussian MakeGaussian(const Vec3& mean, double scale, double opacity, double colour) {
  Gaussian g;
  g.set_mean(mean);
  for (int i = 0; i < 3; ++i) g.p[kLogScale + i] = std::log(scale);
  g.set_rotation(Quat::Identity());
  g.p[kOpacity] = Logit(opacity);
  for (int c = 0; c < 3; ++c) g.p[kColour + c] = colour;
  return g;
}

Mat3 CovarianceFactor(const Gaussian& g) {
  return g.rotation().toRotationMatrix() * g.scale().asDiagonal();
}

// R(q) = [[1-2(y2+z2), 2(xy-wz), 2(xz+wy)], [2(xy+wz), 1-2(x2+z2), 2(yz-wx)],
//         [2(xz-wy), 2(yz+wx), 1-2(x2+y2)]]; entry-wise derivatives.
std::array<Mat3, 4> RotationMatrixDerivatives(const Quat& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  std::array<Mat3, 4> d;
  d[0] << 0, -z, y, z, 0, -x, -y, x, 0;
  d[1] << 0, y, z, y, -2 * x, -w, z, w, -2 * x;
  d[2] << -2 * y, x, w, x, 0, z, -w, z, -2 * y;
  d[3] << -2 * z, -w, x, w, -2 * z, y, x, y, 0;
  for (auto& m : d) m *= 2.0;
  return d;
}

}  // namespace dkvins::map
