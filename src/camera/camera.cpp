#include "camera/camera.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "camera/unified_models.h"
#include "core/error.h"

namespace dkvins {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool AllFinite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Radial-tangential (Brown-Conrady as in OpenCV): normalized (x, y) -> distorted (xd, yd), J = d xd / d x.
Vec2 RadTanDistort(const std::vector<double>& c, const Vec2& p, Mat2* J) {
  const double k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const Vec2 d(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
               y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (J) {
    const double dradial_dr2 = k1 + 2.0 * k2 * r2;  // d radial / d r2; d r2 / dx = 2x
    (*J)(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J)(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return d;
}

// Kannala-Brandt polynomial theta_d(theta) and its derivative.
double KbThetaD(const std::vector<double>& k, double th, double* dth) {
  const double t2 = th * th;
  const double poly = 1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])));
  if (dth) *dth = 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
  return th * poly;
}

// Equidistant: ray p (any z) -> distorted normalized (xd, yd); J = d (xd, yd) / d p.
bool KbDistortRay(const std::vector<double>& k, double max_theta, const Vec3& p, Vec2* d, Mat23* J) {
  const double X = p.x(), Y = p.y(), Z = p.z();
  const double rho2 = X * X + Y * Y;
  const double rho = std::sqrt(rho2);
  const double n2 = rho2 + Z * Z;
  if (!(n2 > 0.0) || !std::isfinite(n2)) return false;
  const double th = std::atan2(rho, Z);
  if (th > max_theta) return false;
  if (rho < 1e-12 * std::sqrt(n2)) {
    // On the optical axis (Z > 0 since th <= max_theta < pi): theta_d ~ rho / Z, pinhole-like.
    *d = Vec2(X / Z, Y / Z);
    if (J) *J << 1.0 / Z, 0.0, -X / (Z * Z), 0.0, 1.0 / Z, -Y / (Z * Z);
    return true;
  }
  double dthd;
  const double thd = KbThetaD(k, th, &dthd);
  const double cx = X / rho, cy = Y / rho;
  *d = Vec2(thd * cx, thd * cy);
  if (J) {
    // d theta / d p = (Z X / (rho n2), Z Y / (rho n2), -rho / n2)
    const Eigen::RowVector3d dth(Z * X / (rho * n2), Z * Y / (rho * n2), -rho / n2);
    const double r3 = rho2 * rho;
    const Eigen::RowVector3d dcx(Y * Y / r3, -X * Y / r3, 0.0);
    const Eigen::RowVector3d dcy(-X * Y / r3, X * X / r3, 0.0);
    J->row(0) = dthd * cx * dth + thd * dcx;
    J->row(1) = dthd * cy * dth + thd * dcy;
  }
  return true;
}

// Smallest r^2 > 0 where d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 s + 5 k2 s^2 vanishes (s = r^2).
double RadTanMaxR2(double k1, double k2) {
  const double a = 5.0 * k2, b = 3.0 * k1, c = 1.0;
  double best = kInf;
  if (std::abs(a) < 1e-300) {
    if (b < 0.0) best = -c / b;
  } else {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      for (double s : {(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)})
        if (s > 0.0) best = std::min(best, s);
    }
  }
  return best;
}

// Largest theta in (0, pi) up to which theta_d(theta) increases (first zero of d theta_d / d theta).
double KbMaxTheta(const std::vector<double>& k) {
  constexpr double kLimit = M_PI - 1e-6;
  constexpr int kSteps = 4000;
  double prev = 0.0;
  for (int i = 1; i <= kSteps; ++i) {
    const double th = kLimit * i / kSteps;
    double dthd;
    KbThetaD(k, th, &dthd);
    if (dthd <= 0.0) {
      // bisect between prev and th
      double lo = prev, hi = th;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        double dm;
        KbThetaD(k, mid, &dm);
        (dm > 0.0 ? lo : hi) = mid;
      }
      return lo * (1.0 - 1e-9);
    }
    prev = th;
  }
  return kLimit;
}

// Solves theta_d(theta) = target for theta in [0, max_theta] (safeguarded Newton + bisection).
bool KbSolveTheta(const std::vector<double>& k, double max_theta, double target, double* theta) {
  if (target < 0.0 || !std::isfinite(target)) return false;
  if (target > KbThetaD(k, max_theta, nullptr)) return false;
  double lo = 0.0, hi = max_theta;
  double th = std::min(target, max_theta);
  for (int it = 0; it < 100; ++it) {
    double dthd;
    const double f = KbThetaD(k, th, &dthd) - target;
    if (std::abs(f) < 1e-15 * std::max(1.0, target)) break;
    (f > 0.0 ? hi : lo) = th;
    double next = (dthd > 0.0) ? th - f / dthd : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - th) < 1e-16) {
      th = next;
      break;
    }
    th = next;
  }
  if (std::abs(KbThetaD(k, th, nullptr) - target) > 1e-10 * std::max(1.0, target)) return false;
  *theta = th;
  return true;
}

// Largest angle to the optical axis inside the projection's valid region (z > -w d) of the
// double sphere (d = |p|, w = w2) and extended unified (d = sqrt(beta rho^2 + z^2)) models.
double UnifiedMaxTheta(DistortionModel m, const std::vector<double>& c) {
  if (m == DistortionModel::kDoubleSphere) {
    const double xi = c[0], w1 = camera_models::UnifiedW(c[1]);
    const double w2 = (w1 + xi) / std::sqrt(2.0 * w1 * xi + xi * xi + 1.0);
    return std::acos(std::clamp(-w2, -1.0, 1.0));
  }
  const double w = camera_models::UnifiedW(c[0]), beta = c[1];
  if (w >= 1.0) return M_PI;
  return M_PI_2 + std::atan(w * std::sqrt(beta) / std::sqrt(1.0 - w * w));
}

// Fisheye models that take any ray: ray -> distorted normalized coordinates, J = d xd / d p.
bool DistortRay(const CameraIntrinsics& k, double max_theta, const Vec3& p, Vec2* d, Mat23* J) {
  switch (k.distortion) {
    case DistortionModel::kEquidistant:
      return KbDistortRay(k.coeffs, max_theta, p, d, J);
    case DistortionModel::kDoubleSphere:
      return camera_models::DoubleSphereProject(k.coeffs[0], k.coeffs[1], p, d, J);
    case DistortionModel::kExtendedUnified:
      return camera_models::ExtendedUnifiedProject(k.coeffs[0], k.coeffs[1], p, d, J);
    default:
      return false;
  }
}

bool IsRayModel(DistortionModel m) {
  return m == DistortionModel::kEquidistant || m == DistortionModel::kDoubleSphere ||
         m == DistortionModel::kExtendedUnified;
}

}  // namespace

DistortionModel ParseDistortionModel(const std::string& name) {
  const std::string n = Lower(name);
  if (n == "none" || n == "pinhole" || n.empty()) return DistortionModel::kNone;
  if (n == "radial-tangential" || n == "radtan" || n == "radial_tangential" || n == "plumb_bob")
    return DistortionModel::kRadialTangential;
  if (n == "equidistant" || n == "kannala-brandt" || n == "kannala_brandt" || n == "fisheye" || n == "equi" ||
      n == "kb4")
    return DistortionModel::kEquidistant;
  if (n == "double-sphere" || n == "double_sphere" || n == "ds") return DistortionModel::kDoubleSphere;
  if (n == "extended-unified" || n == "extended_unified" || n == "eucm") return DistortionModel::kExtendedUnified;
  throw ConfigError(fmt::format(
      "unknown distortion model '{}' (expected none, radial-tangential/radtan, equidistant/kannala-brandt/fisheye, "
      "double-sphere/ds, extended-unified/eucm)",
      name));
}

std::string ToString(DistortionModel m) {
  switch (m) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kRadialTangential:
      return "radial-tangential";
    case DistortionModel::kEquidistant:
      return "equidistant";
    case DistortionModel::kDoubleSphere:
      return "double-sphere";
    case DistortionModel::kExtendedUnified:
      return "extended-unified";
  }
  return "none";
}

size_t DistortionCoefficientCount(DistortionModel m) {
  switch (m) {
    case DistortionModel::kNone:
      return 0;
    case DistortionModel::kDoubleSphere:
    case DistortionModel::kExtendedUnified:
      return 2;
    case DistortionModel::kRadialTangential:
    case DistortionModel::kEquidistant:
      return 4;
  }
  return 4;
}

bool IsFisheyeModel(DistortionModel m) {
  return m == DistortionModel::kEquidistant || m == DistortionModel::kDoubleSphere ||
         m == DistortionModel::kExtendedUnified;
}

std::string CameraModelName(DistortionModel m) {
  if (m == DistortionModel::kDoubleSphere) return "ds";
  if (m == DistortionModel::kExtendedUnified) return "eucm";
  return "pinhole";
}

std::string CameraIntrinsics::Check() const {
  if (width <= 0 || height <= 0) return fmt::format("resolution must be positive, got {}x{}", width, height);
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0.0 || fy <= 0.0)
    return fmt::format("focal lengths must be positive numbers, got fx={} fy={}", fx, fy);
  if (!std::isfinite(cx) || !std::isfinite(cy) || cx < 0.0 || cx > width || cy < 0.0 || cy > height)
    return fmt::format("principal point ({}, {}) must lie inside the {}x{} image", cx, cy, width, height);
  const size_t expected = DistortionCoefficientCount(distortion);
  if (coeffs.size() != expected)
    return fmt::format("distortion model {} needs {} coefficients, got {}", ToString(distortion), expected,
                       coeffs.size());
  if (!AllFinite(coeffs)) return "distortion coefficients must be finite numbers";
  if (distortion == DistortionModel::kRadialTangential) {
    // The radial part must stay invertible at least out to the image corner nearest the centre
    // (a fold inside the image means the coefficients are garbage).
    const double r2max = RadTanMaxR2(coeffs[0], coeffs[1]);
    if (std::isfinite(r2max)) {
      const double rmax = std::sqrt(r2max);
      const double rd_max = rmax * (1.0 + coeffs[0] * r2max + coeffs[1] * r2max * r2max);
      const double xd = std::min(cx, width - cx) / fx, yd = std::min(cy, height - cy) / fy;
      if (std::hypot(xd, yd) >= rd_max)
        return fmt::format(
            "radial-tangential distortion (k1={}, k2={}) folds over inside the image (max distorted radius {:.3f})",
            coeffs[0], coeffs[1], rd_max);
    }
  }
  if (distortion == DistortionModel::kEquidistant) {
    const double th = KbMaxTheta(coeffs);
    if (th < 0.5)  // < ~29 deg of valid field of view: not a fisheye calibration
      return fmt::format("equidistant distortion folds over at theta={:.3f} rad", th);
  }
  if (distortion == DistortionModel::kDoubleSphere) return camera_models::DoubleSphereCheck(coeffs[0], coeffs[1]);
  if (distortion == DistortionModel::kExtendedUnified)
    return camera_models::ExtendedUnifiedCheck(coeffs[0], coeffs[1]);
  return "";
}

bool CameraIntrinsics::operator==(const CameraIntrinsics& o) const {
  return width == o.width && height == o.height && fx == o.fx && fy == o.fy && cx == o.cx && cy == o.cy &&
         distortion == o.distortion && coeffs == o.coeffs;
}

Camera::Camera() : Camera(CameraIntrinsics{}) {}

Camera::Camera(const CameraIntrinsics& intrinsics) : k_(intrinsics) {
  const std::string err = k_.Check();
  if (!err.empty()) throw ConfigError("invalid camera intrinsics: " + err);
  max_r2_ = k_.distortion == DistortionModel::kRadialTangential ? RadTanMaxR2(k_.coeffs[0], k_.coeffs[1]) : kInf;
  max_theta_ = k_.distortion == DistortionModel::kEquidistant ? KbMaxTheta(k_.coeffs)
               : IsRayModel(k_.distortion)                    ? UnifiedMaxTheta(k_.distortion, k_.coeffs)
                                                              : M_PI_2;
}

Mat3 Camera::K() const {
  Mat3 K = Mat3::Identity();
  K(0, 0) = k_.fx;
  K(1, 1) = k_.fy;
  K(0, 2) = k_.cx;
  K(1, 2) = k_.cy;
  return K;
}

bool Camera::Project(const Vec3& p_C, Vec2* uv, Mat23* J) const {
  if (!p_C.allFinite()) return false;
  if (IsRayModel(k_.distortion)) {
    Vec2 d;
    Mat23 Jd;
    if (!DistortRay(k_, max_theta_, p_C, &d, J ? &Jd : nullptr)) return false;
    *uv = Vec2(k_.fx * d.x() + k_.cx, k_.fy * d.y() + k_.cy);
    if (J) {
      J->row(0) = k_.fx * Jd.row(0);
      J->row(1) = k_.fy * Jd.row(1);
    }
    return true;
  }
  const double z = p_C.z();
  if (!(z > 1e-12 * p_C.norm()) || z <= 0.0) return false;
  const Vec2 xy(p_C.x() / z, p_C.y() / z);
  Mat2 Jxy;
  if (!DistortFromNormalized(xy, uv, J ? &Jxy : nullptr)) return false;
  if (J) {
    Mat23 Jn;
    Jn << 1.0 / z, 0.0, -xy.x() / z, 0.0, 1.0 / z, -xy.y() / z;
    *J = Jxy * Jn;
  }
  return true;
}

bool Camera::DistortFromNormalized(const Vec2& xy, Vec2* uv, Mat2* J) const {
  if (!xy.allFinite()) return false;
  Vec2 d;
  Mat2 Jd = Mat2::Identity();
  switch (k_.distortion) {
    case DistortionModel::kNone:
      d = xy;
      break;
    case DistortionModel::kRadialTangential:
      if (xy.squaredNorm() >= max_r2_) return false;
      d = RadTanDistort(k_.coeffs, xy, J ? &Jd : nullptr);
      break;
    case DistortionModel::kEquidistant:
    case DistortionModel::kDoubleSphere:
    case DistortionModel::kExtendedUnified: {
      Mat23 J3;
      if (!DistortRay(k_, max_theta_, Vec3(xy.x(), xy.y(), 1.0), &d, J ? &J3 : nullptr)) return false;
      Jd = J3.leftCols<2>();  // d p / d xy = [I; 0] for p = (x, y, 1)
      break;
    }
  }
  *uv = Vec2(k_.fx * d.x() + k_.cx, k_.fy * d.y() + k_.cy);
  if (J) {
    J->row(0) = k_.fx * Jd.row(0);
    J->row(1) = k_.fy * Jd.row(1);
  }
  return true;
}

bool Camera::UndistortToNormalized(const Vec2& uv, Vec2* xy) const {
  if (!uv.allFinite()) return false;
  const Vec2 d((uv.x() - k_.cx) / k_.fx, (uv.y() - k_.cy) / k_.fy);
  switch (k_.distortion) {
    case DistortionModel::kNone:
      *xy = d;
      return true;
    case DistortionModel::kEquidistant:
    case DistortionModel::kDoubleSphere:
    case DistortionModel::kExtendedUnified: {
      Vec3 b;
      if (!Unproject(uv, &b) || !(b.z() > 1e-9)) return false;
      *xy = Vec2(b.x() / b.z(), b.y() / b.z());
      return true;
    }
    case DistortionModel::kRadialTangential:
      break;
  }
  // Gauss-Newton (square system, so Newton) on distort(x) - d = 0 with step halving, kept inside
  // the monotone region |x|^2 < max_r2.
  Vec2 x = d;
  if (x.squaredNorm() >= max_r2_) x *= std::sqrt(0.5 * max_r2_ / x.squaredNorm());
  Mat2 J;
  Vec2 e = RadTanDistort(k_.coeffs, x, &J) - d;
  double cost = e.squaredNorm();
  for (int it = 0; it < 50 && cost > 1e-26; ++it) {
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) return false;
    const Vec2 step = J.inverse() * e;
    double alpha = 1.0;
    bool improved = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5) {
      const Vec2 xn = x - alpha * step;
      if (xn.squaredNorm() >= max_r2_) continue;
      Mat2 Jn;
      const Vec2 en = RadTanDistort(k_.coeffs, xn, &Jn) - d;
      if (en.squaredNorm() < cost) {
        x = xn;
        e = en;
        J = Jn;
        cost = en.squaredNorm();
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  // Accept only a true solution: residual below 1e-9 px-equivalent and inside the valid region.
  if (!(std::sqrt(cost) * std::max(k_.fx, k_.fy) < 1e-6) || x.squaredNorm() >= max_r2_ || !x.allFinite())
    return false;
  *xy = x;
  return true;
}

bool Camera::Unproject(const Vec2& uv, Vec3* bearing) const {
  if (!uv.allFinite()) return false;
  if (k_.distortion == DistortionModel::kDoubleSphere || k_.distortion == DistortionModel::kExtendedUnified) {
    const Vec2 m((uv.x() - k_.cx) / k_.fx, (uv.y() - k_.cy) / k_.fy);
    Vec3 b;
    const bool ok = k_.distortion == DistortionModel::kDoubleSphere
                        ? camera_models::DoubleSphereUnproject(k_.coeffs[0], k_.coeffs[1], m, &b)
                        : camera_models::ExtendedUnifiedUnproject(k_.coeffs[0], k_.coeffs[1], m, &b);
    // Keep only rays the projection accepts, so that Unproject and Project describe one region.
    Vec2 m2;
    if (!ok || !DistortRay(k_, max_theta_, b, &m2, nullptr)) return false;
    *bearing = b;
    return true;
  }
  if (k_.distortion == DistortionModel::kEquidistant) {
    const Vec2 d((uv.x() - k_.cx) / k_.fx, (uv.y() - k_.cy) / k_.fy);
    const double thd = d.norm();
    if (thd < 1e-14) {
      *bearing = Vec3(d.x(), d.y(), 1.0).normalized();
      return true;
    }
    double th;
    if (!KbSolveTheta(k_.coeffs, max_theta_, thd, &th)) return false;
    const double s = std::sin(th) / thd;
    *bearing = Vec3(s * d.x(), s * d.y(), std::cos(th));
    return true;
  }
  Vec2 xy;
  if (!UndistortToNormalized(uv, &xy)) return false;
  *bearing = Vec3(xy.x(), xy.y(), 1.0).normalized();
  return true;
}

bool Camera::InImage(const Vec2& uv, double border) const {
  return uv.x() >= border && uv.y() >= border && uv.x() <= k_.width - 1 - border &&
         uv.y() <= k_.height - 1 - border;
}

}  // namespace dkvins
