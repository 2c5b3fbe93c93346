// Camera models: pinhole + radial-tangential (EuRoC), pinhole + equidistant (Kannala-Brandt:
// TUM-VI, UZH-FPV), double sphere and extended unified (Usenko et al. 2018: Basalt, TUM-VI).
//
// Frames: camera looks along +z, x right, y down. "Normalized coordinates" are
// (x/z, y/z) of the undistorted ray; "pixels" are raw image coordinates (with distortion),
// integer values at pixel centres.
//
// Models (OpenCV conventions):
//  radtan (k1 k2 p1 p2): r2 = x^2 + y^2, xd = x (1 + k1 r2 + k2 r2^2) + 2 p1 x y + p2 (r2 + 2 x^2),
//                        yd = y (1 + k1 r2 + k2 r2^2) + p1 (r2 + 2 y^2) + 2 p2 x y.
//  equidistant (Kannala-Brandt k1..k4): theta = angle to the optical axis,
//                        theta_d = theta (1 + k1 th^2 + k2 th^4 + k3 th^6 + k4 th^8),
//                        (xd, yd) = theta_d * (x, y) / |(x, y)|.
//  double sphere (xi alpha), extended unified (alpha beta): closed form, see unified_models.h.
//  u = fx xd + cx, v = fy yd + cy.
// Valid range: the distortion must be monotone in the radius (radtan: in r, equidistant: in
// theta); points beyond the first fold are rejected (Project/Unproject return false).
// Double sphere / extended unified: the valid regions of the paper (projection: z > -w d;
// unprojection: a largest image radius when alpha > 0.5).
// Equidistant, double sphere, extended unified: Project/Unproject also handle rays with
// theta >= 90 deg (z <= 0) inside the valid region (fisheye lenses see past 90 deg);
// UndistortToNormalized needs z > 0, so wide-angle users work with bearings (Unproject).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "core/lie.h"
#include "core/types.h"

namespace dkvins {

enum class DistortionModel { kNone, kRadialTangential, kEquidistant, kDoubleSphere, kExtendedUnified };

// "none", "radial-tangential" (also "radtan"), "equidistant" (also "kannala-brandt", "fisheye", "kb4"),
// "double-sphere" (also "ds"), "extended-unified" (also "eucm").
DistortionModel ParseDistortionModel(const std::string& name);  // throws ConfigError
std::string ToString(DistortionModel m);
// Coefficients the model takes: none 0, double-sphere / extended-unified 2, radtan / equidistant 4.
size_t DistortionCoefficientCount(DistortionModel m);
// The camera_model that sensor.yaml and Kalibr write for a model: "ds", "eucm", else "pinhole".
std::string CameraModelName(DistortionModel m);
// Equidistant, double sphere, extended unified: fisheye lenses that take rays at and beyond
// 90 deg, whose pixels per normalized unit fall as cos^2 of the ray angle.
bool IsFisheyeModel(DistortionModel m);

struct CameraIntrinsics {
  int width = 752;
  int height = 480;
  double fx = 458.654, fy = 457.296, cx = 367.215, cy = 248.375;
  DistortionModel distortion = DistortionModel::kRadialTangential;
  // radtan: k1 k2 p1 p2; equidistant: k1 k2 k3 k4; double-sphere: xi alpha;
  // extended-unified: alpha beta; none: empty
  std::vector<double> coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  std::string Check() const;  // "" if valid
  bool operator==(const CameraIntrinsics& o) const;
};

class Camera {
 public:
  Camera();  // EuRoC cam0 defaults
  explicit Camera(const CameraIntrinsics& intrinsics);  // throws ConfigError when Check() fails

  const CameraIntrinsics& intrinsics() const { return k_; }
  int width() const { return k_.width; }
  int height() const { return k_.height; }
  Mat3 K() const;

  // Point in the camera frame -> raw pixel. Returns false if z <= 0 (behind; fisheye models: if
  // the ray is outside the model's valid region) or the distortion is outside its valid range.
  // J (optional) = d uv / d p_C.
  bool Project(const Vec3& p_C, Vec2* uv, Mat23* J = nullptr) const;
  // Raw pixel -> unit bearing in the camera frame (any z for the fisheye models). False if the
  // pixel is outside the valid region or the iteration fails.
  bool Unproject(const Vec2& uv, Vec3* bearing) const;
  // Raw pixel -> normalized undistorted coordinates (x/z, y/z). False if z <= 0 or failure.
  bool UndistortToNormalized(const Vec2& uv, Vec2* xy) const;
  // Normalized undistorted coordinates -> raw pixel (distort + K). J (optional) = d uv / d xy.
  bool DistortFromNormalized(const Vec2& xy, Vec2* uv, Mat2* J = nullptr) const;
  // border <= u <= width-1-border and the same for v.
  bool InImage(const Vec2& uv, double border = 0.0) const;
  // Largest valid undistorted radius^2 (radtan; +inf if unbounded) / angle theta (equidistant;
  // double sphere and extended unified: the angle where the projection's valid region ends).
  double max_valid_r2() const { return max_r2_; }
  double max_valid_theta() const { return max_theta_; }

 private:
  CameraIntrinsics k_;
  double max_r2_ = 0.0;     // radtan/none: largest r^2 with monotone radial distortion
  double max_theta_ = 0.0;  // fisheye models: largest theta of the valid region
};

// A camera with its pose in the body (IMU) frame.
//
// Rolling shutter: the sensor exposes its rows one after another, line_delay_s apart (0: global
// shutter). The image's stamp is the time of its centre row v_c = (height - 1) / 2, so a
// feature at raw pixel row v was exposed at stamp + (v - v_c) * line_delay_s. Why the centre
// and not the first row: the row offsets then average to zero over the image, so the stamp
// stays the image's mean exposure time (a global-shutter estimate on rolling-shutter data is
// not biased by half a readout), and the first-order image-velocity correction the estimator
// applies (reprojection_factors.h) is at most half a readout long instead of a whole one. A
// camera that stamps its first row instead differs by a constant, which td absorbs.
struct CameraCalibration {
  Camera camera;
  SE3 T_B_C;          // camera -> body
  double rate_hz = 20.0;
  double line_delay_s = 0.0;  // time between the exposures of consecutive rows (sensor.yaml line_delay_s)

  bool rolling_shutter() const { return line_delay_s != 0.0; }
  // Exposure time of raw pixel row v relative to the image's stamp, s (0 for a global shutter).
  double RowTimeOffsetS(double v) const { return (v - 0.5 * (camera.height() - 1)) * line_delay_s; }
};

}  // namespace dkvins
