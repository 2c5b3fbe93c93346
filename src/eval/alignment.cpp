#include "eval/alignment.h"

#include <cmath>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::eval {

std::string ToString(Alignment a) {
  switch (a) {
    case Alignment::kNone: return "none";
    case Alignment::kSE3: return "se3";
    case Alignment::kSim3: return "sim3";
    case Alignment::kPosYaw: return "posyaw";
  }
  return "?";
}

Alignment ParseAlignment(const std::string& s) {
  if (s == "none") return Alignment::kNone;
  if (s == "se3") return Alignment::kSE3;
  if (s == "sim3") return Alignment::kSim3;
  if (s == "posyaw") return Alignment::kPosYaw;
  throw ConfigError(fmt::format("alignment '{}' unknown (expected none, se3, sim3 or posyaw)", s));
}

namespace {
Vec3 Mean(const std::vector<Vec3>& pts) {
  Vec3 m = Vec3::Zero();
  for (const Vec3& p : pts) m += p;
  return m / static_cast<double>(pts.size());
}
}  // namespace

AlignResult Umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, bool with_scale) {
  if (src.size() != dst.size()) throw DataError("Umeyama: point sets differ in size");
  if (src.size() < 3)
    throw DataError(fmt::format("Umeyama alignment needs at least 3 associated poses, got {}", src.size()));
  const double n = static_cast<double>(src.size());
  const Vec3 mx = Mean(src), my = Mean(dst);
  double var_x = 0;  // sigma_x^2, eq. 36
  Mat3 cov = Mat3::Zero();  // Sigma_xy, eq. 38
  for (size_t i = 0; i < src.size(); ++i) {
    const Vec3 dx = src[i] - mx;
    var_x += dx.squaredNorm();
    cov += (dst[i] - my) * dx.transpose();
  }
  var_x /= n;
  cov /= n;
  Eigen::JacobiSVD<Mat3> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 S = Mat3::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;  // eq. 43
  const Mat3 R = svd.matrixU() * S * svd.matrixV().transpose();
  double c = 1.0;
  if (with_scale) {
    if (var_x <= 0) throw DataError("Sim(3) alignment: all associated estimate positions coincide");
    c = (svd.singularValues().asDiagonal() * S).trace() / var_x;  // eq. 42
  }
  AlignResult r;
  r.scale = c;
  r.T = SE3(so3::Orthonormalize(R), Vec3(my - c * R * mx));
  return r;
}

AlignResult AlignPositionYaw(const std::vector<Vec3>& src, const std::vector<Vec3>& dst) {
  if (src.size() != dst.size()) throw DataError("position+yaw alignment: point sets differ in size");
  if (src.size() < 2)
    throw DataError(fmt::format("position+yaw alignment needs at least 2 associated poses, got {}", src.size()));
  const Vec3 mx = Mean(src), my = Mean(dst);
  // Minimizing sum |y' - Rz x'|^2 maximizes cos(yaw) A + sin(yaw) B.
  double A = 0, B = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    const Vec3 x = src[i] - mx, y = dst[i] - my;
    A += x.x() * y.x() + x.y() * y.y();
    B += x.x() * y.y() - x.y() * y.x();
  }
  const double yaw = (A == 0 && B == 0) ? 0.0 : std::atan2(B, A);
  const Mat3 Rz = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  AlignResult r;
  r.T = SE3(Rz, Vec3(my - Rz * mx));
  return r;
}

AlignResult Align(const Trajectory& est, const Trajectory& gt, Alignment method) {
  if (method == Alignment::kNone) return AlignResult{};
  std::vector<Vec3> src, dst;
  for (const auto& p : est) src.push_back(p.T_W_B.t());
  for (const auto& p : gt) dst.push_back(p.T_W_B.t());
  if (method == Alignment::kPosYaw) return AlignPositionYaw(src, dst);
  return Umeyama(src, dst, method == Alignment::kSim3);
}

StampedPose ApplyAlignment(const AlignResult& a, const StampedPose& p) {
  StampedPose out = p;
  out.T_W_B = a.T * SE3(p.T_W_B.so3(), Vec3(a.scale * p.T_W_B.t()));
  return out;
}

Trajectory ApplyAlignment(const AlignResult& a, const Trajectory& traj) {
  Trajectory out;
  out.reserve(traj.size());
  for (const auto& p : traj) out.push_back(ApplyAlignment(a, p));
  return out;
}

}  // namespace dkvins::eval
