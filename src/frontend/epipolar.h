// Stereo epipolar geometry on undistorted normalized coordinates, and on bearings (unit rays,
// any direction: fisheye lenses see past 90 deg).
//
// With p_C1 = R p_C0 + t (T_C1_C0 = (R, t)) the essential matrix is E = [t]x R and a correct
// match satisfies x1^T E x0 = 0 for the homogeneous normalized points x0 = (xy0, 1),
// x1 = (xy1, 1) (Hartley & Zisserman, Multiple View Geometry, eq. 9.12).
#pragma once
#include "camera/camera.h"
#include "core/lie.h"
#include "core/types.h"

namespace dkvins::frontend {

// E = [t]x R of T_C1_C0 (maps cam0 points into cam1).
Mat3 EssentialMatrix(const SE3& T_C1_C0);

// Distance of x1 to the epipolar line l = E x0 in the cam1 normalized plane, times focal_px:
// |x1^T E x0| / ||(l0, l1)|| * focal_px, i.e. pixels for a camera of that focal length.
// Returns +inf when the line is undefined (x0 on the baseline).
double EpipolarDistancePx(const Vec2& xy0, const Vec2& xy1, const Mat3& E_10, double focal_px);

// Depths (d0, d1) of the point seen at xy0 in cam0 and xy1 in cam1, with p1 = R p0 + t, by least
// squares on d1 x1 = d0 R x0 + t. False when the rays are (nearly) parallel.
bool TriangulateDepths(const Vec2& xy0, const Vec2& xy1, const Mat3& R, const Vec3& t, double* d0, double* d1);

// Angle between the bearing b1 (cam1) and the epipolar plane of b0 (cam0; normal n = E b0):
// asin(|b1 . n| / (|b1| |n|)), times focal_px (pixels of a camera with that focal length at the
// image centre). Defined for rays in any direction, z <= 0 included (+inf when b0 lies on the
// baseline). For rays near the optical axis it equals EpipolarDistancePx.
double EpipolarAngleDistancePx(const Vec3& b0, const Vec3& b1, const Mat3& E_10, double focal_px);

// The stereo check a camera pair needs: EpipolarDistancePx for pinhole-like cameras (radtan,
// none: the normalized plane is their image), EpipolarAngleDistancePx on the bearings for the
// fisheye models (equidistant, double sphere, extended unified), whose normalized coordinates
// stretch without bound towards 90 deg.
double StereoEpipolarDistancePx(const Vec2& xy0, const Vec2& xy1, const Mat3& E_10, double focal_px,
                                bool wide_angle);
// True for the camera models that take rays at and beyond 90 deg (equidistant, double sphere,
// extended unified): their pairs use the angular stereo check.
bool IsWideAngle(const Camera& camera);

// The right camera of a stereo tracker: its lens, the pose of cam0 in it (p_C1 = R_10 p_C0 +
// t_10), the essential matrix, and the stereo check the pair needs (one set-up for every tracker).
struct StereoPair {
  Camera cam1;
  Mat3 R_10 = Mat3::Identity();
  Vec3 t_10 = Vec3::Zero();
  Mat3 E_10 = Mat3::Zero();
  double focal1 = 1.0;      // cam1's mean focal length: the check's pixels
  bool wide_angle = false;  // a fisheye in the pair: the angular check

  StereoPair() = default;
  StereoPair(const CameraCalibration& cam0, const CameraCalibration& cam1);
  // StereoEpipolarDistancePx of a left/right pair of normalized coordinates.
  double EpipolarDistancePx(const Vec2& xy0, const Vec2& xy1) const {
    return StereoEpipolarDistancePx(xy0, xy1, E_10, focal1, wide_angle);
  }
};

// Pixel -> normalized coordinates for the estimator: Camera::UndistortToNormalized, refused
// (false) when the ray is more than max_ray_angle_deg off the optical axis.
class RayToNormalized {
 public:
  explicit RayToNormalized(double max_ray_angle_deg);
  bool operator()(const Camera& camera, const Vec2& uv, Vec2* xy) const;

 private:
  double max_tan2_;  // +inf at 90 deg
};

}  // namespace dkvins::frontend
