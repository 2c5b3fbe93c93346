// Cases 2-4 of issue 7 on the simulated sequence (sim_faults_fixture.h): damaged rows reach the
// readers and the estimator (IMU gaps, rows out of order or duplicated, a clock jump, NaN/Inf/
// absurd IMU values). Unit label: these also run under ASan. ATE bounds: SimFaults::Bound.
#include "sim_faults_fixture.h"

namespace dkvins::robustness {
namespace {

// Case 2: IMU gaps, rows out of order, duplicate rows.
TEST_P(SimFaults, ImuGapHalfSecond) {
  Prepare();
  EditCsv(imu(), [&](std::string&, long long t) { return t < T(4) || t >= T(4.5); });
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("imu0/data.csv:" + std::to_string(LineOf(imu(), T(4.5))) + ": warning: IMU gap of 50"))
      << result_.Describe();
  ExpectGood(est, 0.1, 4.0, 0.95, Bound(0.48e-3, 2.23e-3));
  ExpectGood(est, 4.5, 10.0, 0.9, Bound(1.60e-3, 1.93e-3));
}

TEST_P(SimFaults, ImuGapThreeSeconds) {
  Prepare();
  EditCsv(imu(), [&](std::string&, long long t) { return t < T(4) || t >= T(7); });
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("warning: IMU gap of 30")) << result_.Describe();
  ExpectGood(est, 0.1, 4.0, 0.95, Bound(0.48e-3, 2.23e-3));
  // The estimator re-initializes once the IMU has been silent for max_imu_gap_s (1 s).
  EXPECT_TRUE(ErrHas("no IMU samples for") || ErrHas("no IMU for")) << result_.Describe();
  EXPECT_GE(Stats()["resets"].get<int>(), 1);
  ExpectGood(est, 8.0, 10.0, 0.9, Bound(2.81e-3, 1.67e-3));
}

TEST_P(SimFaults, ImuRowsOutOfOrderAndDuplicated) {
  Prepare();
  auto lines = ReadLines(imu());
  const int swap = LineOf(imu(), T(3));       // rows swap+0 and swap+1 exchanged
  const int dup = LineOf(imu(), T(6));        // row dup repeated
  std::swap(lines[static_cast<size_t>(swap - 1)], lines[static_cast<size_t>(swap)]);
  lines.insert(lines.begin() + dup, lines[static_cast<size_t>(dup - 1)]);
  WriteLines(imu(), lines);
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("imu0/data.csv:" + std::to_string(swap + 1) + ": warning: timestamp")) << result_.Describe();
  EXPECT_TRUE(ErrHas("is before previous")) << result_.Describe();
  EXPECT_TRUE(ErrHas("imu0/data.csv:" + std::to_string(dup + 1) + ": warning: timestamp")) << result_.Describe();
  EXPECT_TRUE(ErrHas("duplicates previous")) << result_.Describe();
  ExpectGood(est, 0.1, 10.0, 0.97, Bound(0.94e-3, 1.76e-3));
}

TEST_P(SimFaults, FeatureRowsDuplicatedAndOutOfOrder) {
  Prepare();
  auto lines = ReadLines(features());
  const int dup = LineOf(features(), frames_[50]);
  lines.insert(lines.begin() + dup, lines[static_cast<size_t>(dup - 1)]);  // same id twice in a frame
  const int back = LineOf(features(), frames_[120]);
  lines.insert(lines.begin() + back, WithStamp(lines[static_cast<size_t>(back)], frames_[100]));  // earlier stamp
  WriteLines(features(), lines);
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("features0/data.csv:" + std::to_string(dup + 1) + ": warning: feature id")) << result_.Describe();
  EXPECT_TRUE(ErrHas("is before the previous frame")) << result_.Describe();
  ExpectGood(est, 0.1, 10.0, 0.98, Bound(0.95e-3, 1.77e-3));
}

// Case 3: every clock jumps forward by 10 s at t = 5 s.
TEST_P(SimFaults, TimestampJump10s) {
  Prepare();
  const long long jump = 10'000'000'000;
  for (const fs::path& p : {features(), imu(), mav0_ / "state_groundtruth_estimate0/data.csv"})
    EditCsv(p, [&](std::string& l, long long t) {
      if (t >= T(5)) l = WithStamp(l, t + jump);
      return true;
    });
  frames_ = FrameStamps(mav0_);
  gt_ = GroundTruth(mav0_);
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("warning: IMU gap of 1000")) << result_.Describe();
  ExpectGood(est, 0.1, 5.0, 0.95, Bound(0.55e-3, 2.07e-3));
  // After the jump the estimator must resume (re-initialize) and be accurate again.
  ExpectGood(est, 5.0 + 10.0 + 1.5, 10.0 + 10.0, 0.9, Bound(1.24e-3, 1.21e-3));
}

// Case 4: NaN, Inf and 1e6 m/s^2 in IMU rows are dropped with a warning naming file:line.
TEST_P(SimFaults, ImuNanInfAbsurd) {
  Prepare();
  const int l_nan = LineOf(imu(), T(3)), l_inf = LineOf(imu(), T(3.2)), l_big = LineOf(imu(), T(3.4));
  auto lines = ReadLines(imu());
  lines[static_cast<size_t>(l_nan - 1)] = WithField(lines[static_cast<size_t>(l_nan - 1)], 1, "nan");
  lines[static_cast<size_t>(l_inf - 1)] = WithField(lines[static_cast<size_t>(l_inf - 1)], 5, "-inf");
  lines[static_cast<size_t>(l_big - 1)] = WithField(lines[static_cast<size_t>(l_big - 1)], 6, "1e6");
  WriteLines(imu(), lines);
  const Trajectory est = RunOk();
  const std::string f = "imu0/data.csv:";
  EXPECT_TRUE(ErrHas(f + std::to_string(l_nan) + ": warning: column 2 is not finite")) << result_.Describe();
  EXPECT_TRUE(ErrHas(f + std::to_string(l_inf) + ": warning: column 6 is not finite")) << result_.Describe();
  EXPECT_TRUE(ErrHas(f + std::to_string(l_big) + ": warning: |accel| component 1e+06 m/s^2 exceeds 1000"))
      << result_.Describe();
  ExpectGood(est, 0.1, 10.0, 0.98, Bound(0.92e-3, 1.74e-3));
}

INSTANTIATE_TEST_SUITE_P(Backends, SimFaults, kSimFaultBackends, SimFaultBackendName);

}  // namespace
}  // namespace dkvins::robustness
