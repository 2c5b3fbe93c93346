// The MSCKF with a rolling shutter (issue 18/20) on the feature-level simulation (line delay 30 us,
// a 14 ms readout of 480 rows; each observation projected from the pose at its row's time): with
// the line delay known every observation is seen from its clone's pose moved over its row's delay
// (Clone::PoseAfter), and the trajectory is within 1.3x of the global-shutter run's; ignoring the
// line delay costs accuracy. Release suite only (e2e label): three 12 s runs.
#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "eval/metrics.h"
#include "filter/make_estimator.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::filter {
namespace {

double MsckfAte(double line_delay_us, bool line_delay_known, int* resets) {
  sim::SimOptions o = test::CalibrationSimOptions();
  o.line_delay_us = line_delay_us;
  const sim::FeatureSequence s = sim::SimulateFeatures(o);
  std::vector<CameraCalibration> cameras = s.cameras;
  if (!line_delay_known)
    for (CameraCalibration& c : cameras) c.line_delay_s = 0.0;
  backend::EstimatorOptions eo;
  eo.type = backend::kMsckfType;
  const auto e = MakeVioEstimator(eo, MsckfOptions{}, cameras, s.noise);
  const Trajectory est = test::RunOnFeatureSequence(s, e.get());
  *resets = e->stats().resets;
  return eval::ComputeAte(est, test::GroundTruthOf(s), eval::EvalOptions{}).stats.rmse;
}

TEST(MsckfRollingShutter, KnownLineDelayKeepsTheGlobalShutterAccuracyAndIgnoringItDoesNot) {
  int resets_global = 0, resets_known = 0, resets_ignored = 0;
  const double global = MsckfAte(0.0, true, &resets_global);
  const double known = MsckfAte(30.0, true, &resets_known);
  const double ignored = MsckfAte(30.0, false, &resets_ignored);
  std::cout << "MSCKF ATE global shutter " << global << " m, line delay 30 us known " << known << " m, ignored "
            << ignored << " m\n";
  EXPECT_EQ(resets_global, 0);
  EXPECT_EQ(resets_known, 0);
  EXPECT_LT(known, 1.3 * global);
  EXPECT_GT(ignored, 1.5 * known);
}

}  // namespace
}  // namespace dkvins::filter
