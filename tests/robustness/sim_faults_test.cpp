// Cases 1-4, 7, 8 of issue 7 on the simulated sequence (feature level, 10 s, 1 s static start),
// run through `dkvins run`: dropped frames, IMU gaps / disorder / duplicates, a clock jump,
// a camera-IMU clock offset, NaN/Inf/absurd IMU rows, no static start, no motion at all.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "fault_injection.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

// Parameter: the config, the sliding window or the MSCKF back-end (issue 20).
class SimFaults : public ::testing::TestWithParam<std::string> {
 protected:
  void Prepare(const sim::SimOptions& o = DefaultSimOptions()) {
    dir_ = test::ScratchDir();
    data_ = dir_ / "seq";
    WriteSimSequence(o, data_);
    mav0_ = data_ / "mav0";
    frames_ = FrameStamps(mav0_);
    gt_ = GroundTruth(mav0_);
    t0_ = frames_.front();
  }
  long long T(double s) const { return t0_ + static_cast<long long>(s * 1e9); }
  fs::path features() const { return mav0_ / "features0/data.csv"; }
  fs::path imu() const { return mav0_ / "imu0/data.csv"; }
  // Runs the CLI; asserts exit 0, no crash, a finite trajectory.
  Trajectory RunOk() {
    result_ = RunPipeline(data_, dir_ / "out", GetParam());
    EXPECT_FALSE(result_.crashed) << result_.Describe();
    EXPECT_EQ(result_.exit_code, 0) << result_.Describe();
    if (!fs::exists(dir_ / "out/trajectory.tum")) {
      ADD_FAILURE() << "no trajectory written\n" << result_.Describe();
      return {};
    }
    return ReadFiniteTrajectory(dir_ / "out/trajectory.tum");
  }
  nlohmann::json Stats() const {
    std::ifstream in(dir_ / "out/stats.json");
    return nlohmann::json::parse(in);
  }
  // Undamaged part [a, b) s: covered (fraction of frames with an estimate) and accurate.
  void ExpectGood(const Trajectory& est, double a, double b, double min_coverage = 0.95, double max_ate = 0.05) {
    const double cov = Coverage(est, frames_, T(a), T(b));
    const double ate = AteRmse(est, gt_, T(a), T(b));
    std::cout << "  [" << a << ", " << b << ") s: coverage " << cov << ", ATE " << ate << " m\n";
    EXPECT_GE(cov, min_coverage) << "[" << a << ", " << b << ") s";
    EXPECT_LT(ate, max_ate) << "[" << a << ", " << b << ") s";
  }
  // Warnings are logged (stdout), errors go to stderr: look in both.
  bool ErrHas(const std::string& s) const {
    return result_.err.find(s) != std::string::npos || result_.out.find(s) != std::string::npos;
  }
  // 1-based line number of the first data row with this stamp.
  int LineOf(const fs::path& csv, long long stamp) const {
    const auto lines = ReadLines(csv);
    for (size_t i = 0; i < lines.size(); ++i)
      if (!lines[i].empty() && lines[i][0] != '#' && std::atoll(lines[i].c_str()) >= stamp) return static_cast<int>(i + 1);
    return -1;
  }

  fs::path dir_, data_, mav0_;
  std::vector<long long> frames_;
  Trajectory gt_;
  long long t0_ = 0;
  CliResult result_;
};

TEST_P(SimFaults, Clean) {
  Prepare();
  const Trajectory est = RunOk();
  ExpectGood(est, 0.1, 10.0, 0.98, 0.03);
}

// Case 1: one frame missing, and a 1 s burst of missing frames.
TEST_P(SimFaults, DroppedSingleFrame) {
  Prepare();
  const long long drop = frames_[100];
  EditCsv(features(), [&](std::string&, long long t) { return t != drop; });
  const Trajectory est = RunOk();
  EXPECT_EQ(Coverage(est, {drop}, drop, drop + 1), 0.0);
  ExpectGood(est, 0.1, 10.0, 0.97);
}

TEST_P(SimFaults, DroppedBurstOf1s) {
  Prepare();
  EditCsv(features(), [&](std::string&, long long t) { return t < T(4) || t >= T(5); });
  const Trajectory est = RunOk();
  EXPECT_EQ(Coverage(est, frames_, T(4), T(5)), 0.0);
  ExpectGood(est, 0.1, 4.0);
  ExpectGood(est, 5.0, 10.0, 0.95, 0.05);
}

// Case 2: IMU gaps, rows out of order, duplicate rows.
TEST_P(SimFaults, ImuGapHalfSecond) {
  Prepare();
  EditCsv(imu(), [&](std::string&, long long t) { return t < T(4) || t >= T(4.5); });
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("imu0/data.csv:" + std::to_string(LineOf(imu(), T(4.5))) + ": warning: IMU gap of 50"))
      << result_.Describe();
  ExpectGood(est, 0.1, 4.0);
  ExpectGood(est, 4.5, 10.0, 0.9, 0.1);
}

TEST_P(SimFaults, ImuGapThreeSeconds) {
  Prepare();
  EditCsv(imu(), [&](std::string&, long long t) { return t < T(4) || t >= T(7); });
  const Trajectory est = RunOk();
  EXPECT_TRUE(ErrHas("warning: IMU gap of 30")) << result_.Describe();
  ExpectGood(est, 0.1, 4.0);
  // The estimator re-initializes once the IMU has been silent for max_imu_gap_s (1 s).
  EXPECT_TRUE(ErrHas("no IMU samples for") || ErrHas("no IMU for")) << result_.Describe();
  EXPECT_GE(Stats()["resets"].get<int>(), 1);
  ExpectGood(est, 8.0, 10.0, 0.9, 0.02);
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
  ExpectGood(est, 0.1, 10.0, 0.97);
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
  ExpectGood(est, 0.1, 10.0, 0.98);
}

// Case 3: every clock jumps forward by 10 s at t = 5 s; camera and IMU clocks 20 ms apart.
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
  ExpectGood(est, 0.1, 5.0);
  // After the jump the estimator must resume (re-initialize) and be accurate again.
  ExpectGood(est, 5.0 + 10.0 + 1.5, 10.0 + 10.0, 0.9, 0.1);
}

TEST_P(SimFaults, CameraImuClockOffset20ms) {
  Prepare();
  EditCsv(imu(), [&](std::string& l, long long t) {
    l = WithStamp(l, t + 20'000'000);
    return true;
  });
  const Trajectory est = RunOk();
  // Not estimated (no time-offset state): the run completes, the error grows but stays bounded.
  ExpectGood(est, 0.1, 10.0, 0.95, 0.15);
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
  ExpectGood(est, 0.1, 10.0, 0.98, 0.05);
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
  ExpectGood(est, 3.0, 10.0, 0.9, 0.1);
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
  EXPECT_LT(drift, 0.02);
  EXPECT_EQ(Stats()["resets"].get<int>(), 0);
  EXPECT_GE(Coverage(est, frames_, T(0.5), T(9.75)), 0.95);
}

INSTANTIATE_TEST_SUITE_P(Backends, SimFaults,
                         ::testing::Values("configs/euroc/stereo_imu.yaml", "configs/euroc/stereo_imu_msckf.yaml"),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return i.param.find("msckf") != std::string::npos ? std::string("msckf")
                                                                              : std::string("sliding_window");
                         });

}  // namespace
}  // namespace dkvins::robustness
