#include "sim/motion_model.h"

#include <gtest/gtest.h>

#include "io/euroc_calibration.h"
#include "sim/scene.h"

namespace dkvins::sim {
namespace {

const TrajectoryKind kKinds[] = {TrajectoryKind::kEasy, TrajectoryKind::kAggressive, TrajectoryKind::kLoop};

TEST(MotionModel, DerivativesMatchFiniteDifferences) {
  for (TrajectoryKind kind : kKinds) {
    const MotionModel m(kind, 40.0, 3);
    const double h = 1e-5;
    for (double t : {0.5, 1.2, 1.7, 2.3, 2.6, 5.0, 13.7, 27.1, 39.0}) {
      const MotionState s = m.State(t), sp = m.State(t + h), sm = m.State(t - h);
      const Vec3 v_num = (sp.T_W_B.t() - sm.T_W_B.t()) / (2 * h);
      const Vec3 a_num = (sp.v_W - sm.v_W) / (2 * h);
      // R(t+h) = R(t-h) Exp(omega_B 2h) to second order.
      const Vec3 w_num = so3::Log(Mat3(sm.T_W_B.R().transpose() * sp.T_W_B.R())) / (2 * h);
      EXPECT_LT((s.v_W - v_num).norm(), 1e-6) << ToString(kind) << " t=" << t;
      EXPECT_LT((s.a_W - a_num).norm(), 1e-5) << ToString(kind) << " t=" << t;
      EXPECT_LT((s.omega_B - w_num).norm(), 1e-6) << ToString(kind) << " t=" << t;
    }
  }
}

TEST(MotionModel, StaticStartThenSmoothBlend) {
  const MotionModel m(TrajectoryKind::kAggressive, 40.0, 1);
  const MotionState s0 = m.State(0.0), s1 = m.State(0.99);
  EXPECT_LT((s0.T_W_B.t() - s1.T_W_B.t()).norm(), 1e-12);
  EXPECT_LT(s1.v_W.norm() + s1.a_W.norm() + s1.omega_B.norm(), 1e-12);
  // Acceleration is continuous through the blend (no jumps between 1 ms steps).
  for (double t = 0.9; t < 3.0; t += 0.001) EXPECT_LT((m.State(t + 0.001).a_W - m.State(t).a_W).norm(), 0.05) << t;
  EXPECT_GT(m.State(3.0).v_W.norm(), 0.1);
}

TEST(MotionModel, MeanSpeedsAndRotationRatesAsAdvertised) {
  const MotionModel easy(TrajectoryKind::kEasy, 40.0, 1), aggr(TrajectoryKind::kAggressive, 40.0, 1),
      loop(TrajectoryKind::kLoop, 40.0, 1);
  EXPECT_NEAR(easy.MeanSpeed(), 0.7, 0.05);
  EXPECT_NEAR(aggr.MeanSpeed(), 2.0, 0.1);
  EXPECT_GT(loop.MeanSpeed(), 0.5);
  EXPECT_LT(loop.MeanSpeed(), 1.5);
  EXPECT_LT(easy.MaxAngularRate(), 1.0);
  EXPECT_GT(aggr.MaxAngularRate(), 2.0);
  EXPECT_LT(aggr.MaxAngularRate(), 4.5);
  // Other seeds and durations keep the calibrated speed.
  EXPECT_NEAR(MotionModel(TrajectoryKind::kEasy, 20.0, 9).MeanSpeed(), 0.7, 0.05);
}

TEST(MotionModel, LoopRevisitsTheStartTwice) {
  const double duration = 40.0, st = 1.0, bl = 1.5;
  const MotionModel m(TrajectoryKind::kLoop, duration, 5, st, bl);
  const double period = (duration - st - 0.5 * bl) / 3.0;  // in warped time == real time after the blend
  const MotionState s0 = m.State(0.0);
  for (int k = 1; k <= 2; ++k) {
    const MotionState r = m.State(st + 0.5 * bl + k * period);
    EXPECT_LT((r.T_W_B.t() - s0.T_W_B.t()).norm(), 1e-9) << k;
    EXPECT_LT(so3::Log(Mat3(r.T_W_B.R().transpose() * s0.T_W_B.R())).norm(), 1e-9) << k;
  }
  // In between it goes away from the start.
  EXPECT_GT((m.State(st + 0.5 * bl + 0.5 * period).T_W_B.t() - s0.T_W_B.t()).norm(), 1.0);
}

TEST(MotionModel, StaysInFreeSpaceAndCamerasLookSideways) {
  const Scene scene = Scene::MakeRoomConstant();
  const CameraCalibration cam0 = io::EurocCam0();
  for (TrajectoryKind kind : kKinds)
    for (std::uint32_t seed : {1u, 2u, 3u}) {
      const MotionModel m(kind, 40.0, seed);
      for (double t = 0.0; t <= 40.0; t += 0.01) {
        const MotionState s = m.State(t);
        ASSERT_TRUE(scene.IsFree(s.T_W_B.t(), 0.3)) << ToString(kind) << " t=" << t << " p=" << s.T_W_B.t().transpose();
        const Vec3 axis = (s.T_W_B * cam0.T_B_C).R().col(2);
        ASSERT_LT(std::abs(axis.z()), 0.6) << ToString(kind) << " t=" << t;  // looks at the walls
        // Body x is (roughly) up, as for the EuRoC IMU.
        ASSERT_GT(s.T_W_B.R()(2, 0), 0.8) << ToString(kind) << " t=" << t;
      }
    }
}

}  // namespace
}  // namespace dkvins::sim
