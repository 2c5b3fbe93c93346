// Online calibration in the MSCKF (issue 20) on the feature-level simulation, the targets of the
// sliding window's tests (tests/backend/time_offset_test.cpp, online_extrinsics_test.cpp) run
// through the filter: camera stamps shifted by +20 / -15 ms (truth td = -shift) recovered within
// 2 ms after 10 s with the trajectory as accurate as the unshifted run's; cam0's T_B_C perturbed
// by 2 deg and 3 cm recovered within 0.3 deg and 1 cm on aggressive motion.
#include <iostream>

#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "eval/metrics.h"
#include "filter/make_estimator.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::filter {
namespace {

sim::FeatureSequence Simulate(sim::TrajectoryKind kind, double shift_ms, std::uint32_t seed, double duration_s = 12.0,
                              int landmarks = 800) {
  sim::SimOptions o;
  o.trajectory = kind;
  o.duration_s = duration_s;
  o.num_landmarks = landmarks;
  o.pixel_noise_sigma = 0.5;
  o.seed = seed;
  o.progress = false;
  o.cam_time_shift_ms = shift_ms;
  return sim::SimulateFeatures(o);
}

struct CalibratedRun {
  backend::CalibrationStats calib;
  double td_at_10s = 0;  // estimate of the last keyframe that left the window by 10 s
  double ate_m = 0;
  int resets = 0;
};

MsckfOptions FifteenClones() {
  MsckfOptions mo;
  mo.max_clones = 15;  // as configs/euroc/stereo_imu_msckf.yaml
  return mo;
}

CalibratedRun RunMsckf(const sim::FeatureSequence& s, const std::vector<CameraCalibration>& cams,
                       const backend::EstimatorOptions& eo, const MsckfOptions& mo = FifteenClones()) {
  backend::EstimatorOptions o = eo;
  o.type = backend::kMsckfType;
  const auto e = MakeVioEstimator(o, mo, cams, s.noise);
  const Trajectory est = test::RunOnFeatureSequence(s, e.get());
  CalibratedRun r;
  r.calib = e->stats().calibration;
  const Timestamp t10 = s.frames.front().t + FromSeconds(10.0);
  for (const auto& [t, td] : r.calib.td_history)
    if (t <= t10) r.td_at_10s = td;
  r.ate_m = eval::ComputeAte(est, test::GroundTruthOf(s), eval::EvalOptions{}).stats.rmse;
  r.resets = e->stats().resets;
  return r;
}

backend::EstimatorOptions WithTd(bool estimate_td, double td_s = 0.0) {
  backend::EstimatorOptions o;
  o.estimate_td = estimate_td;
  o.td_s = td_s;
  return o;
}

double UnshiftedAte() {
  static const double ate = [] {
    const auto s = Simulate(sim::TrajectoryKind::kEasy, 0.0, 5);
    return RunMsckf(s, s.cameras, WithTd(false)).ate_m;
  }();
  return ate;
}

void ExpectTdRecovered(double shift_ms) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, shift_ms, 5);
  const CalibratedRun r = RunMsckf(s, s.cameras, WithTd(true));
  const double truth = -shift_ms * 1e-3;
  std::cout << "msckf shift " << shift_ms << " ms: td " << r.calib.td_s * 1e3 << " ms (at 10 s " << r.td_at_10s * 1e3
            << ", truth " << truth * 1e3 << "), ATE " << r.ate_m << " m vs " << UnshiftedAte() << " m unshifted\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_TRUE(r.calib.td_estimated);
  EXPECT_GT(r.calib.td_history.size(), 50u);
  EXPECT_NEAR(r.td_at_10s, truth, 2e-3);
  EXPECT_NEAR(r.calib.td_s, truth, 2e-3);
  EXPECT_LT(r.ate_m, 1.3 * UnshiftedAte());
}

TEST(MsckfCalibration, CameraStampsLateBy20msGiveTdWithin2msAfter10s) { ExpectTdRecovered(20.0); }

// td > 0: each frame's clone lies past the IMU handed over with it (the newest sample is held).
TEST(MsckfCalibration, CameraStampsEarlyBy15msGiveTdWithin2msAfter10s) { ExpectTdRecovered(-15.0); }

TEST(MsckfCalibration, SynchronizedDataKeepsTdNearZero) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 0.0, 5);
  const CalibratedRun r = RunMsckf(s, s.cameras, WithTd(true));
  std::cout << "msckf no shift: td " << r.calib.td_s * 1e3 << " ms, ATE " << r.ate_m << " m\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_NEAR(r.calib.td_s, 0.0, 2e-3);
  EXPECT_LT(r.ate_m, 1.3 * UnshiftedAte());
}

// A known offset (estimator.td_s, not estimated) shifts the clones without a td state.
TEST(MsckfCalibration, KnownFixedOffsetGivesTheUnshiftedAccuracy) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 20.0, 5);
  const CalibratedRun off = RunMsckf(s, s.cameras, WithTd(false));
  const CalibratedRun fixed = RunMsckf(s, s.cameras, WithTd(false, -0.020));
  std::cout << "msckf shift 20 ms: ATE " << off.ate_m << " m ignored, " << fixed.ate_m << " m with td_s = -20 ms\n";
  EXPECT_TRUE(fixed.calib.td_history.empty());
  EXPECT_DOUBLE_EQ(fixed.calib.td_s, -0.020);
  EXPECT_LT(fixed.ate_m, 1.1 * UnshiftedAte());
  EXPECT_LT(fixed.ate_m, off.ate_m);
}

const SE3 kPerturbation(so3::ExpQuat(Vec3(1.0, -1.0, 0.5).normalized() * (2.0 * M_PI / 180.0)),
                        Vec3(0.02, -0.015, 0.0158));  // 2 deg, 3 cm

struct ExtrinsicResult {
  CalibratedRun run, fixed;
  double ate_true_m = 0;  // with the true extrinsics, not estimated
  double rot_err_deg = 0, trans_err_m = 0;
};

// shipped: the options of configs/euroc/stereo_imu_msckf.yaml that differ from the defaults
// (the initializer's and the filter's pixel sigmas, the noise scales, the triangulation bound, the
// fixed hand-over covariance), else the
// defaults with 15 clones.
ExtrinsicResult RunPerturbed(const sim::FeatureSequence& s, bool shipped = false, double per_camera_sigma_rad = 0.0) {
  std::vector<CameraCalibration> cams = s.cameras;
  const SE3 truth = cams[0].T_B_C;
  cams[0].T_B_C = truth * kPerturbation;
  backend::EstimatorOptions fixed;
  MsckfOptions mo = FifteenClones();
  if (shipped) {
    fixed.pixel_sigma = 1.5;
    fixed.accel_noise_scale = fixed.gyro_noise_scale = 2.0;
    mo.init_covariance_from_window = false;
    mo.pixel_sigma = 1.5;
    mo.max_triangulation_rms_px = 1.5;
  }
  backend::EstimatorOptions o = fixed;
  o.estimate_extrinsics = true;
  ExtrinsicResult r;
  MsckfOptions estimating = mo;
  estimating.per_camera_extrinsic_sigma_rad = per_camera_sigma_rad;
  r.run = RunMsckf(s, cams, o, estimating);
  r.fixed = RunMsckf(s, cams, fixed, mo);
  r.ate_true_m = RunMsckf(s, s.cameras, fixed, mo).ate_m;
  std::cout << "msckf with the true extrinsics: ATE " << r.ate_true_m << " m\n";
  const SE3& est = r.run.calib.T_B_C.at(0);
  r.rot_err_deg = so3::Log((truth.Inverse() * est).so3()).norm() * 180.0 / M_PI;
  r.trans_err_m = (est.t() - truth.t()).norm();
  const auto& c = r.run.calib;
  std::cout << "msckf cam0 error " << r.rot_err_deg << " deg, " << r.trans_err_m * 100 << " cm (" << c.extrinsics_status
            << ", released in " << c.solves_extrinsics_released << " frames, fixed in " << c.solves_extrinsics_fixed
            << "); ATE " << r.run.ate_m << " m vs " << r.fixed.ate_m << " m fixed\n";
  return r;
}

TEST(MsckfCalibration, Cam0PerturbedBy2DegAnd3cmIsRecoveredOnAggressiveMotion) {
  const ExtrinsicResult r = RunPerturbed(Simulate(sim::TrajectoryKind::kAggressive, 0.0, 7));
  EXPECT_EQ(r.run.resets, 0);
  EXPECT_GT(r.run.calib.solves_extrinsics_released, 0);
  EXPECT_EQ(r.run.calib.extrinsics_status, "estimated");
  EXPECT_LT(r.rot_err_deg, 0.3);
  EXPECT_LT(r.trans_err_m, 0.01);
  EXPECT_LT(r.run.ate_m, r.fixed.ate_m);
}

const sim::FeatureSequence& GentleSequence() {  // scripts/bench_calibration.sh's `easy`: 20 s, seed 1
  static const sim::FeatureSequence s = Simulate(sim::TrajectoryKind::kEasy, 0.0, 1, 20.0, 4000);
  return s;
}

void ExpectRecoveredAgainstCam1(const ExtrinsicResult& r) {
  EXPECT_EQ(r.run.resets, 0);
  EXPECT_EQ(r.run.calib.solves_extrinsics_released, 0);
  EXPECT_NE(r.run.calib.extrinsics_status.find("cam1's fixed at sensor.yaml"), std::string::npos);
  EXPECT_LT(r.rot_err_deg, 0.3);
  EXPECT_LT(r.trans_err_m, 0.01);
}

// Gentle motion (rotation about one axis): the rig's translation is not excited and is held at
// cam1's sensor.yaml value, but cam0's rotation and its translation against cam1 (the stereo
// baseline) are estimated, with the shipped stereo options. Held too, the wrong baseline broke the
// stereo geometry and the filter diverged (here: cam0 1.7 deg off, ATE 9.2 m; held at sensor.yaml
// 9.0 m). The sparse 12 s scene of the tests above (800 landmarks, seed 7) still diverges
// (docs/msckf.md).
TEST(MsckfCalibration, Cam0PerturbedBy2DegAnd3cmIsRecoveredAgainstCam1OnGentleMotion) {
  const ExtrinsicResult r = RunPerturbed(GentleSequence(), true);
  ExpectRecoveredAgainstCam1(r);
  EXPECT_LT(r.run.ate_m, 0.05);  // not diverged: 20 s, the rotations converge in the first seconds
}

// msckf.per_camera_extrinsic_sigma_rad: each camera's own tracks while the rotations are
// uncertain, so that the stereo rows cannot pull them along the rotation they confuse with the
// depths; the first seconds then cost far less (4.8 cm ATE without).
TEST(MsckfCalibration, PerCameraTracksWhileTheRotationsAreUncertainKeepTheAteWithinTenTimesTheTrueExtrinsics) {
  const ExtrinsicResult r = RunPerturbed(GentleSequence(), true, 0.02);
  ExpectRecoveredAgainstCam1(r);
  EXPECT_LT(r.run.ate_m, 10.0 * r.ate_true_m);
}

}  // namespace
}  // namespace dkvins::filter
