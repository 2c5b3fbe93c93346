#include "frontend/epipolar.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dkvins::frontend {

Mat3 EssentialMatrix(const SE3& T_C1_C0) { return Hat(T_C1_C0.t()) * T_C1_C0.R(); }

double EpipolarDistancePx(const Vec2& xy0, const Vec2& xy1, const Mat3& E_10, double focal_px) {
  const Vec3 l = E_10 * Vec3(xy0.x(), xy0.y(), 1.0);
  const double n = std::hypot(l.x(), l.y());
  if (!(n > 1e-15)) return std::numeric_limits<double>::infinity();
  return std::abs(Vec3(xy1.x(), xy1.y(), 1.0).dot(l)) / n * focal_px;
}

bool TriangulateDepths(const Vec2& xy0, const Vec2& xy1, const Mat3& R, const Vec3& t, double* d0, double* d1) {
  const Vec3 a = R * Vec3(xy0.x(), xy0.y(), 1.0);
  const Vec3 b = Vec3(xy1.x(), xy1.y(), 1.0);
  // Normal equations of [a, -b] d = -t.
  const double aa = a.dot(a), ab = -a.dot(b), bb = b.dot(b);
  const double ra = -a.dot(t), rb = b.dot(t);
  const double det = aa * bb - ab * ab;
  if (!(std::abs(det) > 1e-12 * aa * bb)) return false;
  *d0 = (bb * ra - ab * rb) / det;
  *d1 = (aa * rb - ab * ra) / det;
  return std::isfinite(*d0) && std::isfinite(*d1);
}

double EpipolarAngleDistancePx(const Vec3& b0, const Vec3& b1, const Mat3& E_10, double focal_px) {
  const Vec3 n = E_10 * b0;
  const double nn = n.norm() * b1.norm();
  if (!(nn > 1e-15)) return std::numeric_limits<double>::infinity();
  return std::asin(std::min(1.0, std::abs(b1.dot(n)) / nn)) * focal_px;
}

bool IsWideAngle(const Camera& camera) {
  const DistortionModel m = camera.intrinsics().distortion;
  return IsFisheyeModel(m);
}

StereoPair::StereoPair(const CameraCalibration& cam0, const CameraCalibration& cam1_calibration)
    : cam1(cam1_calibration.camera) {
  const SE3 T_C1_C0 = cam1_calibration.T_B_C.Inverse() * cam0.T_B_C;
  R_10 = T_C1_C0.R();
  t_10 = T_C1_C0.t();
  E_10 = EssentialMatrix(T_C1_C0);
  focal1 = 0.5 * (cam1.intrinsics().fx + cam1.intrinsics().fy);
  wide_angle = IsWideAngle(cam0.camera) || IsWideAngle(cam1);
}

RayToNormalized::RayToNormalized(double max_ray_angle_deg)
    : max_tan2_(max_ray_angle_deg >= 90.0 ? std::numeric_limits<double>::infinity()
                                          : std::pow(std::tan(max_ray_angle_deg * M_PI / 180.0), 2)) {}

bool RayToNormalized::operator()(const Camera& camera, const Vec2& uv, Vec2* xy) const {
  Vec2 n;
  if (!camera.UndistortToNormalized(uv, &n) || !(n.squaredNorm() <= max_tan2_)) return false;
  *xy = n;
  return true;
}

double StereoEpipolarDistancePx(const Vec2& xy0, const Vec2& xy1, const Mat3& E_10, double focal_px,
                                bool wide_angle) {
  if (!wide_angle) return EpipolarDistancePx(xy0, xy1, E_10, focal_px);
  return EpipolarAngleDistancePx(Vec3(xy0.x(), xy0.y(), 1.0), Vec3(xy1.x(), xy1.y(), 1.0), E_10, focal_px);
}

}  // namespace dkvins::frontend
