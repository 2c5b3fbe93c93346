// Online extrinsics (issue 18) on the feature-level simulation: cam0's T_B_C given to the
// estimator perturbed by 2 deg and 3 cm (the observations come from the true rig). On the
// aggressive trajectory the window rotates about several axes and the extrinsics are released and
// recovered. Whole runs: Release suite only (the excitation test itself, on synthetic rotations, is
// in online_calibration_test.cpp).
#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "backend/online_calibration.h"
#include "eval/metrics.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::backend {
namespace {

struct ExtrinsicRun {
  double rot_err_deg = 0, trans_err_m = 0, ate_m = 0;
  CalibrationStats calib;
  int resets = 0;
};

const SE3 kPerturbation(so3::ExpQuat(Vec3(1.0, -1.0, 0.5).normalized() * (2.0 * M_PI / 180.0)),
                        Vec3(0.02, -0.015, 0.0158));  // 2 deg, 3 cm

ExtrinsicRun RunPerturbed(sim::TrajectoryKind kind, bool estimate) {
  sim::SimOptions o;
  o.trajectory = kind;
  o.duration_s = 12.0;
  o.num_landmarks = 800;
  o.pixel_noise_sigma = 0.5;
  o.seed = 7;
  o.progress = false;
  const sim::FeatureSequence s = sim::SimulateFeatures(o);
  std::vector<CameraCalibration> cams = s.cameras;
  const SE3 truth = cams[0].T_B_C;
  cams[0].T_B_C = truth * kPerturbation;
  EstimatorOptions eo = test::IterationBoundedOptions();
  eo.estimate_extrinsics = estimate;
  Estimator e(eo, cams, s.noise);
  const Trajectory est = test::RunOnFeatureSequence(s, &e);
  const Trajectory gt = test::GroundTruthOf(s);
  ExtrinsicRun r;
  r.calib = e.stats().calibration;
  const SE3 d = truth.Inverse() * r.calib.T_B_C.at(0);
  r.rot_err_deg = so3::Log(d.so3()).norm() * 180.0 / M_PI;
  r.trans_err_m = (r.calib.T_B_C.at(0).t() - truth.t()).norm();
  r.ate_m = eval::ComputeAte(est, gt, eval::EvalOptions{}).stats.rmse;
  r.resets = e.stats().resets;
  return r;
}

TEST(OnlineExtrinsics, Cam0PerturbedBy2DegAnd3cmIsRecoveredOnAggressiveMotion) {
  const ExtrinsicRun fixed = RunPerturbed(sim::TrajectoryKind::kAggressive, false);
  const ExtrinsicRun r = RunPerturbed(sim::TrajectoryKind::kAggressive, true);
  std::cout << "aggressive: cam0 error " << r.rot_err_deg << " deg, " << r.trans_err_m * 100 << " cm ("
            << r.calib.extrinsics_status << ", released in " << r.calib.solves_extrinsics_released << " solves, fixed in "
            << r.calib.solves_extrinsics_fixed << "); ATE " << r.ate_m << " m vs " << fixed.ate_m << " m fixed\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_GT(r.calib.solves_extrinsics_released, 0);
  EXPECT_LT(r.rot_err_deg, 0.3);
  EXPECT_LT(r.trans_err_m, 0.01);
  EXPECT_LE(r.ate_m, fixed.ate_m * 1.05);
}

// Gentle motion: either the window never rotates about two axes (the extrinsics stay at the
// perturbed sensor.yaml value and the stats say so) or they are recovered; never worse than fixed.
TEST(OnlineExtrinsics, OnEasyMotionRecoveredOrReportedNotExcitedAndNeverWorseThanFixed) {
  const ExtrinsicRun fixed = RunPerturbed(sim::TrajectoryKind::kEasy, false);
  const ExtrinsicRun r = RunPerturbed(sim::TrajectoryKind::kEasy, true);
  std::cout << "easy: cam0 error " << r.rot_err_deg << " deg, " << r.trans_err_m * 100 << " cm ("
            << r.calib.extrinsics_status << ", released in " << r.calib.solves_extrinsics_released << " solves); ATE "
            << r.ate_m << " m vs " << fixed.ate_m << " m fixed\n";
  EXPECT_EQ(r.resets, 0);
  if (r.calib.solves_extrinsics_released == 0) {
    EXPECT_EQ(r.calib.extrinsics_status.rfind("not excited", 0), 0u) << r.calib.extrinsics_status;
    EXPECT_NEAR(r.rot_err_deg, 2.0, 1e-6);
  } else {
    EXPECT_EQ(r.calib.extrinsics_status, "estimated");
    EXPECT_LT(r.rot_err_deg, 0.3);
    EXPECT_LT(r.trans_err_m, 0.01);
  }
  EXPECT_LE(r.ate_m, fixed.ate_m * 1.05);
}

}  // namespace
}  // namespace dkvins::backend
