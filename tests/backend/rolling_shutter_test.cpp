// Rolling shutter (issue 18) on the feature-level simulation: every observation projected from the
// pose at its row's time (SimOptions::line_delay_us = 30, a 14 ms readout of 480 rows). With the
// line delay known (CameraCalibration::line_delay_s, as sensor.yaml gives it) the sliding window
// moves each observation to its frame's state time by its row's delay, and the trajectory must be
// within 1.3x of the global-shutter run's; ignoring it must cost accuracy (the test shows the
// correction matters). With the camera stamps also shifted, td estimation composes with the row times.
#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "eval/metrics.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::backend {
namespace {

struct RsRun {
  double ate_m = 0;
  double td_s = 0;
  int resets = 0;
};

RsRun RunRollingShutter(double line_delay_us, bool line_delay_known, double shift_ms = 0.0, bool estimate_td = false) {
  sim::SimOptions o = test::CalibrationSimOptions();
  o.line_delay_us = line_delay_us;
  o.cam_time_shift_ms = shift_ms;
  const sim::FeatureSequence s = sim::SimulateFeatures(o);
  std::vector<CameraCalibration> cameras = s.cameras;
  if (!line_delay_known)
    for (CameraCalibration& c : cameras) c.line_delay_s = 0.0;
  EstimatorOptions eo = test::IterationBoundedOptions();
  eo.estimate_td = estimate_td;
  Estimator e(eo, cameras, s.noise);
  const Trajectory est = test::RunOnFeatureSequence(s, &e);
  RsRun r;
  r.ate_m = eval::ComputeAte(est, test::GroundTruthOf(s), eval::EvalOptions{}).stats.rmse;
  r.td_s = e.time_offset_s();
  r.resets = e.stats().resets;
  return r;
}

double GlobalShutterAte() {
  static const double ate = RunRollingShutter(0.0, true).ate_m;
  return ate;
}

TEST(RollingShutter, KnownLineDelayKeepsTheGlobalShutterAccuracyAndIgnoringItDoesNot) {
  const RsRun known = RunRollingShutter(30.0, true), ignored = RunRollingShutter(30.0, false);
  std::cout << "ATE global shutter " << GlobalShutterAte() << " m, line delay 30 us known " << known.ate_m
            << " m, ignored " << ignored.ate_m << " m\n";
  EXPECT_EQ(known.resets, 0);
  EXPECT_LT(known.ate_m, 1.3 * GlobalShutterAte());
  EXPECT_GT(ignored.ate_m, 1.5 * known.ate_m);
}

TEST(RollingShutter, ComposesWithTheEstimatedTimeOffset) {
  // Camera stamps 20 ms late (td = -20 ms) on the rolling-shutter sequence, td estimated from 0.
  const RsRun r = RunRollingShutter(30.0, true, 20.0, true);
  std::cout << "line delay 30 us, stamps +20 ms: td " << r.td_s * 1e3 << " ms, ATE " << r.ate_m << " m\n";
  EXPECT_EQ(r.resets, 0);
  EXPECT_NEAR(r.td_s, -0.020, 1e-3);
  EXPECT_LT(r.ate_m, 1.3 * GlobalShutterAte());
}

}  // namespace
}  // namespace dkvins::backend
