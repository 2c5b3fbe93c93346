#include "io/euroc_calibration.h"

#include <array>

namespace dkvins::io {
namespace {

SE3 FromRowMajor(const double (&d)[16]) {
  Mat4 T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = d[4 * r + c];
  // The published matrices are orthonormal to ~1e-9; project to be exact.
  return SE3(so3::Orthonormalize(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
}

// One EuRoC camera from its published sensor.yaml: 752x480 at 20 Hz, radial-tangential.
CameraCalibration EurocCamera(double fx, double fy, double cx, double cy, const std::array<double, 4>& radtan,
                              const double (&T_B_C)[16]) {
  CameraIntrinsics k;
  k.width = 752;
  k.height = 480;
  k.fx = fx;
  k.fy = fy;
  k.cx = cx;
  k.cy = cy;
  k.distortion = DistortionModel::kRadialTangential;
  k.coeffs.assign(radtan.begin(), radtan.end());
  CameraCalibration c;
  c.camera = Camera(k);
  c.T_B_C = FromRowMajor(T_B_C);
  c.rate_hz = 20.0;
  return c;
}

}  // namespace

CameraCalibration EurocCam0() {
  const double T[16] = {0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
                        0.999557249008,  0.0149672133247, 0.025715529948,   -0.064676986768,
                        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
                        0.0, 0.0, 0.0, 1.0};
  return EurocCamera(458.654, 457.296, 367.215, 248.375, {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}, T);
}

CameraCalibration EurocCam1() {
  const double T[16] = {0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
                        0.999598781151,  0.0130119051815, 0.0251588363115, 0.0453689425024,
                        -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
                        0.0, 0.0, 0.0, 1.0};
  return EurocCamera(457.587, 456.134, 379.999, 255.238, {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05}, T);
}

std::vector<CameraCalibration> EurocStereoRig() { return {EurocCam0(), EurocCam1()}; }

ImuNoise EurocImuNoise() {
  ImuNoise n;
  n.gyro_noise_density = 1.6968e-04;
  n.gyro_random_walk = 1.9393e-05;
  n.accel_noise_density = 2.0000e-3;
  n.accel_random_walk = 3.0000e-3;
  n.rate_hz = 200.0;
  return n;
}

}  // namespace dkvins::io
