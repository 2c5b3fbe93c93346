#include <cmath>

#include <fmt/format.h>

#include "camera/unified_models.h"

namespace dkvins::camera_models {

bool DoubleSphereProject(double xi, double alpha, const Vec3& p, Vec2* m, Mat23* J) {
  const double x = p.x(), y = p.y(), z = p.z();
  const double d1 = p.norm();
  if (!(d1 > 0.0) || !std::isfinite(d1)) return false;
  const double w1 = UnifiedW(alpha);
  const double w2 = (w1 + xi) / std::sqrt(2.0 * w1 * xi + xi * xi + 1.0);
  if (!(z > -w2 * d1)) return false;
  const double e = xi * d1 + z;  // z of the point shifted onto the second sphere's centre
  const double d2 = std::sqrt(x * x + y * y + e * e);
  const double den = alpha * d2 + (1.0 - alpha) * e;
  if (!(den > 0.0)) return false;
  *m = Vec2(x / den, y / den);
  if (J) {
    // d den / d p through d1, e and d2 (chain rule on eq. 41).
    const Eigen::RowVector3d dd1 = p.transpose() / d1;
    const Eigen::RowVector3d de = xi * dd1 + Eigen::RowVector3d(0.0, 0.0, 1.0);
    const Eigen::RowVector3d dd2 = (Eigen::RowVector3d(x, y, 0.0) + e * de) / d2;
    const Eigen::RowVector3d dden = alpha * dd2 + (1.0 - alpha) * de;
    J->row(0) = Eigen::RowVector3d(1.0 / den, 0.0, 0.0) - (x / (den * den)) * dden;
    J->row(1) = Eigen::RowVector3d(0.0, 1.0 / den, 0.0) - (y / (den * den)) * dden;
  }
  return true;
}

bool DoubleSphereUnproject(double xi, double alpha, const Vec2& m, Vec3* bearing) {
  const double r2 = m.squaredNorm();
  if (!std::isfinite(r2)) return false;
  if (alpha > 0.5 && r2 > 1.0 / (2.0 * alpha - 1.0)) return false;  // eq. 48
  const double mz = (1.0 - alpha * alpha * r2) / (alpha * std::sqrt(1.0 - (2.0 * alpha - 1.0) * r2) + 1.0 - alpha);
  const double disc = mz * mz + (1.0 - xi * xi) * r2;
  if (!(disc >= 0.0)) return false;
  const double k = (mz * xi + std::sqrt(disc)) / (mz * mz + r2);  // eq. 46
  const Vec3 b(k * m.x(), k * m.y(), k * mz - xi);
  const double n = b.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  *bearing = b / n;  // already unit up to rounding
  return true;
}

std::string DoubleSphereCheck(double xi, double alpha) {
  if (!std::isfinite(xi) || !std::isfinite(alpha)) return "double-sphere xi and alpha must be finite numbers";
  if (!(alpha >= 0.0 && alpha < 1.0)) return fmt::format("double-sphere alpha must be in [0, 1), got {}", alpha);
  if (!(xi > -1.0 && xi < 1.0)) return fmt::format("double-sphere xi must be in (-1, 1), got {}", xi);
  return "";
}

}  // namespace dkvins::camera_models
