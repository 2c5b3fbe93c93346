#include "map/spherical_harmonics.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace dkvins::map {
namespace {

// The normalization constants of the header's basis.
constexpr double kY0 = 0.28209479177387814;   // 1 / (2 sqrt(pi))
constexpr double kK1 = 0.48860251190291992;   // sqrt(3 / (4 pi))
constexpr double kA2 = 1.0925484305920792;    // sqrt(15 / (4 pi))
constexpr double kB2 = 0.31539156525252005;   // sqrt(5 / (16 pi))
constexpr double kC2 = 0.54627421529603959;   // sqrt(15 / (16 pi))
constexpr double kE0 = 0.59004358992664352;   // sqrt(35 / (32 pi))
constexpr double kE1 = 2.8906114426405538;    // sqrt(105 / (4 pi))
constexpr double kE2 = 0.45704579946446572;   // sqrt(21 / (32 pi))
constexpr double kE3 = 0.3731763325901154;    // sqrt(7 / (16 pi))
constexpr double kE5 = 1.4453057213202769;    // sqrt(105 / (16 pi))

// 32 directions spread over the sphere (Fibonacci lattice) for the band rotations.
const std::vector<Vec3>& SampleDirections() {
  static const std::vector<Vec3> dirs = [] {
    std::vector<Vec3> d;
    const int n = 32;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
      const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(1.0 - z * z);
      d.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return d;
  }();
  return dirs;
}

}  // namespace

void ShBasis(int degree, const Vec3& d, double* Y, Vec3* dY) {
  const double x = d.x(), y = d.y(), z = d.z();
  Y[0] = kY0;
  if (dY) dY[0].setZero();
  if (degree < 1) return;
  Y[1] = -kK1 * y;
  Y[2] = kK1 * z;
  Y[3] = -kK1 * x;
  if (dY) {
    dY[1] = {0, -kK1, 0};
    dY[2] = {0, 0, kK1};
    dY[3] = {-kK1, 0, 0};
  }
  if (degree < 2) return;
  const double xx = x * x, yy = y * y, zz = z * z;
  Y[4] = kA2 * x * y;
  Y[5] = -kA2 * y * z;
  Y[6] = kB2 * (2 * zz - xx - yy);
  Y[7] = -kA2 * x * z;
  Y[8] = kC2 * (xx - yy);
  if (dY) {
    dY[4] = {kA2 * y, kA2 * x, 0};
    dY[5] = {0, -kA2 * z, -kA2 * y};
    dY[6] = {-2 * kB2 * x, -2 * kB2 * y, 4 * kB2 * z};
    dY[7] = {-kA2 * z, 0, -kA2 * x};
    dY[8] = {2 * kC2 * x, -2 * kC2 * y, 0};
  }
  if (degree < 3) return;
  Y[9] = -kE0 * y * (3 * xx - yy);
  Y[10] = kE1 * x * y * z;
  Y[11] = -kE2 * y * (4 * zz - xx - yy);
  Y[12] = kE3 * z * (2 * zz - 3 * xx - 3 * yy);
  Y[13] = -kE2 * x * (4 * zz - xx - yy);
  Y[14] = kE5 * z * (xx - yy);
  Y[15] = -kE0 * x * (xx - 3 * yy);
  if (dY) {
    dY[9] = {-6 * kE0 * x * y, -kE0 * (3 * xx - 3 * yy), 0};
    dY[10] = {kE1 * y * z, kE1 * x * z, kE1 * x * y};
    dY[11] = {2 * kE2 * x * y, -kE2 * (4 * zz - xx - 3 * yy), -8 * kE2 * y * z};
    dY[12] = {-6 * kE3 * x * z, -6 * kE3 * y * z, kE3 * (6 * zz - 3 * xx - 3 * yy)};
    dY[13] = {-kE2 * (4 * zz - 3 * xx - yy), 2 * kE2 * x * y, -8 * kE2 * x * z};
    dY[14] = {2 * kE5 * x * z, -2 * kE5 * y * z, kE5 * (xx - yy)};
    dY[15] = {-kE0 * (3 * xx - 3 * yy), 6 * kE0 * x * y, 0};
  }
}

void ShColour(int degree, int channels, const double* dc, const std::vector<double>& rest, const Vec3& v,
              double* colour, bool* clamped) {
  const int K = ShRestPerChannel(degree);
  double Y[ShCoefficients(kMaxShDegree)];
  const double n = v.norm();
  ShBasis(degree, n > 0 ? Vec3(v / n) : Vec3(0, 0, 1), Y);
  for (int c = 0; c < channels; ++c) {
    double s = dc[c];
    if (!rest.empty())
      for (int j = 1; j <= K; ++j) s += rest[c * K + j - 1] * Y[j];
    clamped[c] = s < 0;
    colour[c] = std::max(0.0, s);
  }
}

Vec3 ShColourBackward(int degree, int channels, const std::vector<double>& rest, const Vec3& v,
                      const double* dL_dcolour, const bool* clamped, double* g_rest) {
  const int K = ShRestPerChannel(degree);
  double Y[ShCoefficients(kMaxShDegree)];
  Vec3 dY[ShCoefficients(kMaxShDegree)];
  const double n = v.norm();
  if (!(n > 0)) return Vec3::Zero();
  const Vec3 d = v / n;
  ShBasis(degree, d, Y, dY);
  Vec3 g_d = Vec3::Zero();
  for (int c = 0; c < channels; ++c) {
    if (clamped[c]) continue;
    const double gc = dL_dcolour[c];
    for (int j = 1; j <= K; ++j) {
      g_rest[c * K + j - 1] += gc * Y[j];
      if (!rest.empty()) g_d += gc * rest[c * K + j - 1] * dY[j];
    }
  }
  // d = v / |v|: dd/dv = (I - d d^T) / |v|.
  return (g_d - d * d.dot(g_d)) / n;
}

void RotateSh(int degree, int channels, const Mat3& R, std::vector<double>* rest) {
  const int K = ShRestPerChannel(degree);
  if (degree < 1 || rest->empty()) return;
  std::vector<double>& r = *rest;
  for (int c = 0; c < channels; ++c) {
    // Band 1 is C1 a.d with a = (-k2, -k0, k1): the rotated colour is C1 (R a).d.
    double* k = &r[c * K];
    const Vec3 a = R * Vec3(-k[2], -k[0], k[1]);
    k[0] = -a.y();
    k[1] = a.z();
    k[2] = -a.x();
  }
  if (degree < 2) return;
  const std::vector<Vec3>& dirs = SampleDirections();
  const int N = static_cast<int>(dirs.size());
  for (int l = 2; l <= degree; ++l) {
    const int first = l * l, w = 2 * l + 1;
    // Band l's rotation M: Y_l(D) M = Y_l(R^T D) at the sample directions D, so that the new
    // coefficients M k reproduce the old colour at R^T d along d.
    Eigen::MatrixXd A(N, w), B(N, w);
    double Y[ShCoefficients(kMaxShDegree)];
    for (int i = 0; i < N; ++i) {
      ShBasis(l, dirs[i], Y);
      for (int m = 0; m < w; ++m) A(i, m) = Y[first + m];
      ShBasis(l, R.transpose() * dirs[i], Y);
      for (int m = 0; m < w; ++m) B(i, m) = Y[first + m];
    }
    const Eigen::MatrixXd M = A.colPivHouseholderQr().solve(B);
    for (int c = 0; c < channels; ++c) {
      Eigen::Map<Eigen::VectorXd> k(&r[c * K + first - 1], w);
      const Eigen::VectorXd rotated = M * k;
      k = rotated;
    }
  }
}

}  // namespace dkvins::map
