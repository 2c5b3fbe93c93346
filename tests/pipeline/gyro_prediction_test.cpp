// Gyro rotation hint for the tracker: integrated body rate turned into the camera rotation.
#include "pipeline/gyro_prediction.h"

#include <gtest/gtest.h>

namespace dkvins::pipeline {
namespace {

// 200 Hz samples from t0 to t1 (offset so they never fall on frame times) of rate(t).
template <typename Rate>
ImuSamples Samples(double t0, double t1, Rate rate) {
  ImuSamples imu;
  for (double t = t0 + 0.0013; t <= t1; t += 0.005) {
    ImuSample s;
    s.t = FromSeconds(t);
    s.gyro = rate(ToSeconds(s.t));
    imu.push_back(s);
  }
  return imu;
}

// A camera mounted rotated in the body (like EuRoC's cam0, looking sideways / forwards).
SE3 CameraInBody() { return SE3(so3::Exp(Vec3(0.3, -1.2, 1.6)), Vec3(0.05, -0.02, 0.01)); }

TEST(GyroPrediction, ConstantRateMovesAFixedPointLikeTheCamera) {
  // The body turns at a constant rate w (body frame): R_W_B(t) = Exp(w t). A world point seen
  // by the camera at frame k-1 must be mapped by the prediction onto where the camera sees it
  // at frame k: p_Ck = R_Ck_Ckm1 p_Ckm1.
  const Vec3 w(0.4, -1.1, 2.0);  // rad/s, aggressive
  const SE3 T_B_C = CameraInBody();
  GyroRotationPredictor pred(T_B_C);
  pred.AddImu(Samples(-0.5, 2.0, [&](double) { return w; }));
  const Mat3 R_B_C = T_B_C.R();
  auto R_W_C = [&](double t) { return Mat3(so3::Exp(w * t) * R_B_C); };
  const Vec3 p_W(0.7, -0.2, 3.0);
  EXPECT_FALSE(pred.Predict(FromSeconds(0.0)).has_value());  // no previous frame yet
  pred.FrameTracked(FromSeconds(0.0));
  for (int k = 1; k <= 10; ++k) {
    const double tkm1 = 0.05 * (k - 1), tk = 0.05 * k;
    const auto R = pred.Predict(FromSeconds(tk));
    ASSERT_TRUE(R.has_value()) << k;
    const Vec3 p_Ckm1 = R_W_C(tkm1).transpose() * p_W;
    const Vec3 p_Ck = R_W_C(tk).transpose() * p_W;
    EXPECT_LT((*R * p_Ckm1 - p_Ck).norm(), 1e-9) << k;
    // Without the camera-in-body rotation the error would be large (the test sees the mount).
    const Mat3 R_body_only = so3::Exp(w * 0.05).transpose();
    EXPECT_GT((R_body_only * p_Ckm1 - p_Ck).norm(), 1e-2) << k;
    pred.FrameTracked(FromSeconds(tk));
  }
}

TEST(GyroPrediction, LinearlyChangingRateIsIntegratedExactly) {
  // Rate about a fixed axis growing linearly: the angle is the integral a t + b t^2 / 2.
  const Vec3 axis = Vec3(1, 2, -2).normalized();
  const double a = 0.5, b = 4.0;
  const ImuSamples imu = Samples(0.0, 1.0, [&](double t) { return Vec3((a + b * t) * axis); });
  const double t0 = 0.2, t1 = 0.25;
  const auto R = IntegrateGyro(imu, FromSeconds(t0), FromSeconds(t1));
  ASSERT_TRUE(R.has_value());
  const double angle = a * (t1 - t0) + 0.5 * b * (t1 * t1 - t0 * t0);
  EXPECT_LT((so3::Log(*R) - angle * axis).norm(), 1e-9);
}

TEST(GyroPrediction, NoSamplesOrEmptyIntervalGiveNothing) {
  EXPECT_FALSE(IntegrateGyro({}, 0, 10).has_value());
  const ImuSamples imu = Samples(0.0, 1.0, [](double) { return Vec3(1, 0, 0); });
  EXPECT_FALSE(IntegrateGyro(imu, 10, 10).has_value());
  EXPECT_FALSE(IntegrateGyro(imu, 10, 5).has_value());
  // Outside the samples the rate is held: still a rotation of the right size.
  const auto R = IntegrateGyro(imu, FromSeconds(2.0), FromSeconds(2.1));
  ASSERT_TRUE(R.has_value());
  EXPECT_NEAR(so3::Log(*R).x(), 0.1, 1e-12);
}

TEST(GyroPrediction, SkippedFramesAccumulateAndResetForgets) {
  // A frame whose tracking failed is not marked: the next prediction spans both intervals.
  const Vec3 w(0, 0, 1.0);
  GyroRotationPredictor pred(SE3::Identity());
  pred.AddImu(Samples(-0.1, 1.0, [&](double) { return w; }));
  pred.FrameTracked(FromSeconds(0.1));
  const auto R = pred.Predict(FromSeconds(0.2));  // frame 0.15 skipped
  ASSERT_TRUE(R.has_value());
  EXPECT_NEAR(so3::Log(*R).z(), -0.1, 1e-12);  // camera = body: R_Ck_Ckm1 = Exp(w dt)^T
  pred.Reset();
  EXPECT_FALSE(pred.Predict(FromSeconds(0.3)).has_value());
}

}  // namespace
}  // namespace dkvins::pipeline
