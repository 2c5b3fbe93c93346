#include "filter/feature_triangulation.h"

#include <cmath>

#include <Eigen/Dense>

namespace dkvins::filter {
namespace {

// Largest angle between the rays (radians).
double MaxRayAngle(const std::vector<SE3>& T_W_C, const std::vector<Vec2>& xy) {
  double best = 0;
  const Vec3 d0 = (T_W_C[0].R() * xy[0].homogeneous()).normalized();
  for (size_t i = 1; i < xy.size(); ++i) {
    const Vec3 d = (T_W_C[i].R() * xy[i].homogeneous()).normalized();
    best = std::max(best, std::acos(std::clamp(d0.dot(d), -1.0, 1.0)));
  }
  return best;
}

// Point in the anchor frame minimizing the squared distances to all rays.
bool LinearGuess(const std::vector<SE3>& T_A_C, const std::vector<Vec2>& xy, Vec3* p_A) {
  Mat3 A = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (size_t i = 0; i < xy.size(); ++i) {
    const Vec3 d = (T_A_C[i].R() * xy[i].homogeneous()).normalized();
    const Mat3 P = Mat3::Identity() - d * d.transpose();
    A += P;
    b += P * T_A_C[i].t();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(A);
  if (es.eigenvalues()(0) < 1e-9 * es.eigenvalues()(2)) return false;
  *p_A = A.ldlt().solve(b);
  return p_A->allFinite();
}

Triangulation Failed(const char* why) {
  Triangulation r;
  r.why = why;
  return r;
}

}  // namespace

Triangulation TriangulateFeature(const std::vector<SE3>& T_W_C, const std::vector<Vec2>& xy,
                                 const TriangulationOptions& o) {
  Triangulation r;
  const int n = static_cast<int>(xy.size());
  if (n < 2 || T_W_C.size() != xy.size()) return Failed("fewer than two observations");
  if (MaxRayAngle(T_W_C, xy) < o.min_angle_deg * M_PI / 180.0) {
    r = Failed("too little parallax");
    r.low_parallax = true;
    return r;
  }
  const SE3 T_A_W = T_W_C[0].Inverse();
  std::vector<SE3> T_C_A(n), T_A_C(n);
  for (int i = 0; i < n; ++i) {
    T_A_C[i] = T_A_W * T_W_C[i];
    T_C_A[i] = T_A_C[i].Inverse();
  }
  Vec3 p_A;
  if (!LinearGuess(T_A_C, xy, &p_A) || p_A.z() < o.min_depth_m) return Failed("no linear solution in front");
  Vec3 x(p_A.x() / p_A.z(), p_A.y() / p_A.z(), 1.0 / p_A.z());  // alpha, beta, rho
  double cost = 0;
  for (int it = 0; it < o.max_iterations; ++it) {
    Mat3 H = Mat3::Zero();
    Vec3 g = Vec3::Zero();
    cost = 0;
    for (int i = 0; i < n; ++i) {
      // rho * p_Ci = R_CA (alpha, beta, 1) + rho t_CA: same projection, smooth in rho.
      const Mat3 R = T_C_A[i].R();
      const Vec3 h = R * Vec3(x(0), x(1), 1.0) + x(2) * T_C_A[i].t();
      if (h.z() <= 1e-9) return Failed("behind a camera");
      const Vec2 e = h.head<2>() / h.z() - xy[i];
      Mat23 Jp;
      Jp << 1 / h.z(), 0, -h.x() / (h.z() * h.z()), 0, 1 / h.z(), -h.y() / (h.z() * h.z());
      Mat3 Jh;
      Jh << R.col(0), R.col(1), T_C_A[i].t();
      const Mat23 J = Jp * Jh;
      H += J.transpose() * J;
      g += J.transpose() * e;
      cost += e.squaredNorm();
    }
    const Vec3 dx = (H + 1e-9 * Mat3::Identity()).ldlt().solve(-g);
    if (!dx.allFinite()) return Failed("singular");
    x += dx;
    if (dx.norm() < 1e-8) break;
  }
  if (!(x(2) > 1.0 / o.max_depth_m) || !(x(2) < 1.0 / o.min_depth_m)) return Failed("depth out of range");
  p_A = Vec3(x(0), x(1), 1.0) / x(2);
  double sq = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 p_C = T_C_A[i] * p_A;
    if (p_C.z() < o.min_depth_m) return Failed("behind a camera");
    sq += (p_C.head<2>() / p_C.z() - xy[i]).squaredNorm();
  }
  r.rms = std::sqrt(sq / n);
  if (r.rms > o.max_rms) return Failed("reprojection error too large");
  r.p_W = T_W_C[0] * p_A;
  r.ok = true;
  return r;
}

}  // namespace dkvins::filter
