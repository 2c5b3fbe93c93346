// Cases 1, 3, 7 of issue 7 on the simulated sequence (sim_faults_fixture.h) that test the
// estimator's behaviour on undamaged rows: dropped frames, a camera-IMU clock offset, no static
// start, no motion at all. Release suite only (e2e label). ATE bounds: SimFaults::Bound.
#include "sim_faults_fixture.h"

namespace dkvins::robustness {
namespace {

TEST_P(SimFaults, Clean) {
  Prepare();
  const Trajectory est = RunOk();
  ExpectGood(est, 0.1, 10.0, 0.98, Bound(0.95e-3, 1.77e-3));
}

// Case 1: one frame missing, and a 1 s burst of missing frames.
TEST_P(SimFaults, DroppedSingleFrame) {
  Prepare();
  const long long drop = frames_[100];
  EditCsv(features(), [&](std::string&, long long t) { return t != drop; });
  const Trajectory est = RunOk();
  EXPECT_EQ(Coverage(est, {drop}, drop, drop + 1), 0.0);
  ExpectGood(est, 0.1, 10.0, 0.97, Bound(0.94e-3, 1.78e-3));
}

TEST_P(SimFaults, DroppedBurstOf1s) {
  Prepare();
  EditCsv(features(), [&](std::string&, long long t) { return t < T(4) || t >= T(5); });
  const Trajectory est = RunOk();
  EXPECT_EQ(Coverage(est, frames_, T(4), T(5)), 0.0);
  ExpectGood(est, 0.1, 4.0, 0.95, Bound(0.48e-3, 2.23e-3));
  ExpectGood(est, 5.0, 10.0, 0.95, Bound(0.77e-3, 1.34e-3));
}

// Case 3: camera and IMU clocks 20 ms apart.
TEST_P(SimFaults, CameraImuClockOffset20ms) {
  Prepare();
  EditCsv(imu(), [&](std::string& l, long long t) {
    l = WithStamp(l, t + 20'000'000);
    return true;
  });
  const Trajectory est = RunOk();
  // Not estimated (estimate_td is off in these configs): the run completes, the error grows ~10x
  // (issue 18 estimates it) but stays bounded.
  ExpectGood(est, 0.1, 10.0, 0.95, Bound(9.87e-3, 9.40e-3));
}

// Case 7: no static start (moving fast from the first frame), and no motion at all.
TEST_P(SimFaults, StartsMovingFast) {
  sim::SimOptions o = DefaultSimOptions();
  o.trajectory = sim::TrajectoryKind::kAggressive;
  o.static_s = 0;
  o.blend_s = 0;
  Prepare(o);
  const Trajectory est = RunOk();
  const std::string init = Stats()["init_method"].get<std::string>();
  std::cout << "  init: " << init << "\n";
  EXPECT_EQ(init.find("static"), std::string::npos) << init;
  ExpectGood(est, 3.0, 10.0, 0.9, Bound(1.75e-3, 2.66e-3));
}

TEST_P(SimFaults, NeverMoves) {
  sim::SimOptions o = DefaultSimOptions();
  o.static_s = 9.9;
  o.blend_s = 0;
  Prepare(o);
  // The simulator squeezes its whole figure into the last 0.1 s (tens of m/s): cut it off, so
  // the sequence really never moves.
  EditCsv(features(), [&](std::string&, long long t) { return t < T(9.8); });
  EditCsv(imu(), [&](std::string&, long long t) { return t < T(9.8); });
  const Trajectory est = RunOk();
  ASSERT_FALSE(est.empty());
  double drift = 0;
  for (const auto& p : est) drift = std::max(drift, (p.T_W_B.t() - est.front().T_W_B.t()).norm());
  std::cout << "  drift while static: " << drift << " m, resets " << Stats()["resets"] << "\n";
  EXPECT_LT(drift, Bound(1.30e-3, 0.31e-3));
  EXPECT_EQ(Stats()["resets"].get<int>(), 0);
  EXPECT_GE(Coverage(est, frames_, T(0.5), T(9.75)), 0.95);
}

INSTANTIATE_TEST_SUITE_P(Backends, SimFaults, kSimFaultBackends, SimFaultBackendName);

}  // namespace
}  // namespace dkvins::robustness
