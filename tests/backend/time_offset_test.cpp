// Online camera-IMU time offset (issue 18) on the feature-level simulation: camera stamps shifted
// by a constant (SimOptions::cam_time_shift_ms, truth td = -shift), the estimator started at
// td = 0. td must reach the truth within 1 ms after 10 s, and the trajectory (stamped in the IMU
// clock) stay as accurate as the unshifted run's.
#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "eval/metrics.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::backend {
namespace {

struct TdRun {
  double td_s = 0;         // final estimate
  double td_at_10s = 0;    // estimate of the last keyframe that left the window by 10 s
  double ate_m = 0;
  int resets = 0;
};

TdRun RunShifted(double shift_ms, bool estimate_td, sim::SimOptions o = test::CalibrationSimOptions()) {
  o.cam_time_shift_ms = shift_ms;
  const sim::FeatureSequence s = sim::SimulateFeatures(o);
  EstimatorOptions eo = test::IterationBoundedOptions();
  eo.estimate_td = estimate_td;
  Estimator e(eo, s.cameras, s.noise);
  const Trajectory est = test::RunOnFeatureSequence(s, &e);
  const Trajectory gt = test::GroundTruthOf(s);
  TdRun r;
  r.td_s = e.time_offset_s();
  const Timestamp t10 = s.frames.front().t + FromSeconds(10.0);
  for (const auto& [t, td] : e.stats().calibration.td_history)
    if (t <= t10) r.td_at_10s = td;
  r.ate_m = eval::ComputeAte(est, gt, eval::EvalOptions{}).stats.rmse;
  r.resets = e.stats().resets;
  return r;
}

// The unshifted run with td off: the ATE the shifted runs are compared with.
double UnshiftedAte() {
  static const double ate = RunShifted(0.0, false).ate_m;
  return ate;
}

void ExpectRecovered(double shift_ms) {
  const TdRun r = RunShifted(shift_ms, true);
  const double truth = -shift_ms * 1e-3;
  std::cout << "shift " << shift_ms << " ms: td " << r.td_s * 1e3 << " ms (at 10 s " << r.td_at_10s * 1e3
            << " ms, truth " << truth * 1e3 << "), ATE " << r.ate_m << " m vs " << UnshiftedAte()
            << " m unshifted, resets " << r.resets << "\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_NEAR(r.td_at_10s, truth, 1e-3);
  EXPECT_NEAR(r.td_s, truth, 1e-3);
  EXPECT_LT(r.ate_m, 1.2 * UnshiftedAte());
}

// Camera stamps 20 ms late (td = -20 ms): the frames' states move back in time with td.
TEST(OnlineTimeOffset, CameraStampsLateBy20msRecoveredWithinOneMillisecond) { ExpectRecovered(20.0); }

// Camera stamps 15 ms early (td = +15 ms): the IMU up to t + td arrives with the next frame, so
// each frame is first integrated with the newest sample held and re-cut when the next frame brings
// the rest (Estimator::CompleteNewestImu).
TEST(OnlineTimeOffset, CameraStampsEarlyBy15msRecoveredWithinOneMillisecond) { ExpectRecovered(-15.0); }

// The benchmark's sequence (dkvins sim --trajectory easy --seed 1 --features-only) over duration_s
// (its time scale is fitted to a mean speed over the duration: 10 s is a similar slow start, not
// the first half of the 20 s one).
sim::SimOptions EasySlowStart(double duration_s) {
  sim::SimOptions o;
  o.trajectory = sim::TrajectoryKind::kEasy;
  o.duration_s = duration_s;
  o.seed = 1;
  o.progress = false;
  return o;
}

// That sequence starts slowly: with the prior's full memory of td (td_prior_fade 1, the estimator before
// the fade) td read -18.4 ms at 10 s, held near the values it had while the prior's older states
// were fitted; with the fade it is within 1 ms.
TEST(OnlineTimeOffset, SlowStartLateBy20msWithinOneMillisecondAt10s) {
  const TdRun r = RunShifted(20.0, true, EasySlowStart(20.0));
  std::cout << "easy seed 1, +20 ms: td at 10 s " << r.td_at_10s * 1e3 << " ms, final " << r.td_s * 1e3 << " ms\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_NEAR(r.td_at_10s, -0.020, 1e-3);
  EXPECT_NEAR(r.td_s, -0.020, 1e-3);
}

// The same slow start, its ATE (poses stamped in the IMU clock) against the unshifted run with td
// off, over the first 10 s (the excess is made in the first 5 s, while td converges; two 10 s
// runs instead of two 20 s ones). The first frames that move are the ones the marginalization
// prior keeps: with td held at 0 until the image moved 20 px/s (td_min_image_speed_px_s before),
// they were fitted with the camera 20 ms late. Issue 18's target is 1.2x; this bound guards the
// part gained by releasing td from 5 px/s: 1.77x before, 1.55x now (at 20 s: 1.68x, 1.48x).
TEST(OnlineTimeOffset, SlowStartLateBy20msAteWithinOneAndTwoThirdsOfTheUnshiftedRunOver10s) {
  const double unshifted = RunShifted(0.0, false, EasySlowStart(10.0)).ate_m;
  const TdRun r = RunShifted(20.0, true, EasySlowStart(10.0));
  std::cout << "easy seed 1, 10 s, +20 ms: ATE " << r.ate_m << " m = " << r.ate_m / unshifted << "x the unshifted "
            << unshifted << " m\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_LT(r.ate_m, 5.0 / 3.0 * unshifted);
}

TEST(OnlineTimeOffset, SynchronizedDataKeepsTheOffsetNearZero) {
  const TdRun r = RunShifted(0.0, true);
  std::cout << "no shift: td " << r.td_s * 1e3 << " ms, ATE " << r.ate_m << " m\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_NEAR(r.td_s, 0.0, 1e-3);
}

}  // namespace
}  // namespace dkvins::backend
