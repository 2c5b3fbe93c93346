#include "pipeline/gyro_prediction.h"

#include <algorithm>

namespace dkvins::pipeline {
namespace {

// Rate at time t: linear between the samples around t, held outside them.
Vec3 RateAt(const ImuSamples& imu, Timestamp t) {
  if (t <= imu.front().t) return imu.front().gyro;
  if (t >= imu.back().t) return imu.back().gyro;
  const auto hi = std::lower_bound(imu.begin(), imu.end(), t, [](const ImuSample& s, Timestamp v) { return s.t < v; });
  const auto lo = hi - 1;
  const double a = static_cast<double>(t - lo->t) / static_cast<double>(hi->t - lo->t);
  return (1.0 - a) * lo->gyro + a * hi->gyro;
}

}  // namespace

std::optional<Mat3> IntegrateGyro(const ImuSamples& imu, Timestamp t0, Timestamp t1) {
  if (imu.empty() || t1 <= t0) return std::nullopt;
  // Breakpoints: t0, the sample times inside (t0, t1), t1; midpoint rule on each piece (exact
  // for the piecewise-linear rate up to the rotation's non-commutativity).
  Mat3 R = Mat3::Identity();
  Timestamp a = t0;
  auto next = std::upper_bound(imu.begin(), imu.end(), t0, [](Timestamp v, const ImuSample& s) { return v < s.t; });
  while (a < t1) {
    const Timestamp b = (next != imu.end() && next->t < t1) ? next->t : t1;
    if (next != imu.end() && next->t < t1) ++next;
    const double dt = ToSeconds(b - a);
    const Vec3 w = 0.5 * (RateAt(imu, a) + RateAt(imu, b));
    R = R * so3::Exp(w * dt);
    a = b;
  }
  return so3::Orthonormalize(R);
}

void GyroRotationPredictor::AddImu(const ImuSamples& imu) {
  for (const ImuSample& s : imu)
    if (imu_.empty() || s.t > imu_.back().t) imu_.push_back(s);  // drop duplicates / out of order
}

std::optional<Mat3> GyroRotationPredictor::Predict(Timestamp t) const {
  if (!last_frame_) return std::nullopt;
  const auto R_Bkm1_Bk = IntegrateGyro(imu_, *last_frame_, t);
  if (!R_Bkm1_Bk) return std::nullopt;
  return Mat3(R_B_C_.transpose() * R_Bkm1_Bk->transpose() * R_B_C_);
}

void GyroRotationPredictor::FrameTracked(Timestamp t) {
  last_frame_ = t;
  // Keep the last sample at or before t (the rate is interpolated from it) and everything after.
  auto first_after = std::upper_bound(imu_.begin(), imu_.end(), t, [](Timestamp v, const ImuSample& s) { return v < s.t; });
  if (first_after != imu_.begin()) imu_.erase(imu_.begin(), first_after - 1);
}

}  // namespace dkvins::pipeline
