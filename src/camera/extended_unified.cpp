#include <cmath>

#include <fmt/format.h>

#include "camera/unified_models.h"

namespace dkvins::camera_models {

bool ExtendedUnifiedProject(double alpha, double beta, const Vec3& p, Vec2* m, Mat23* J) {
  const double x = p.x(), y = p.y(), z = p.z();
  const double d = std::sqrt(beta * (x * x + y * y) + z * z);
  if (!(d > 0.0) || !std::isfinite(d)) return false;
  if (!(z > -UnifiedW(alpha) * d)) return false;  // eq. 31-32
  const double den = alpha * d + (1.0 - alpha) * z;
  if (!(den > 0.0)) return false;
  *m = Vec2(x / den, y / den);
  if (J) {
    const Eigen::RowVector3d dd(beta * x / d, beta * y / d, z / d);
    const Eigen::RowVector3d dden = alpha * dd + Eigen::RowVector3d(0.0, 0.0, 1.0 - alpha);
    J->row(0) = Eigen::RowVector3d(1.0 / den, 0.0, 0.0) - (x / (den * den)) * dden;
    J->row(1) = Eigen::RowVector3d(0.0, 1.0 / den, 0.0) - (y / (den * den)) * dden;
  }
  return true;
}

bool ExtendedUnifiedUnproject(double alpha, double beta, const Vec2& m, Vec3* bearing) {
  const double r2 = m.squaredNorm();
  if (!std::isfinite(r2)) return false;
  if (alpha > 0.5 && r2 > 1.0 / (beta * (2.0 * alpha - 1.0))) return false;  // eq. 36
  const double mz =
      (1.0 - beta * alpha * alpha * r2) / (alpha * std::sqrt(1.0 - (2.0 * alpha - 1.0) * beta * r2) + 1.0 - alpha);
  const Vec3 b(m.x(), m.y(), mz);  // eq. 33-35, normalized
  const double n = b.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  *bearing = b / n;
  return true;
}

std::string ExtendedUnifiedCheck(double alpha, double beta) {
  if (!std::isfinite(alpha) || !std::isfinite(beta)) return "extended-unified alpha and beta must be finite numbers";
  if (!(alpha >= 0.0 && alpha < 1.0)) return fmt::format("extended-unified alpha must be in [0, 1), got {}", alpha);
  if (!(beta > 0.0)) return fmt::format("extended-unified beta must be positive, got {}", beta);
  return "";
}

}  // namespace dkvins::camera_models
