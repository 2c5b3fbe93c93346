// The fault-injection fixture on the simulated sequence (feature level, 10 s, 1 s static start,
// seed 3), run through `dkvins run --deterministic` with either back-end. Shared by
// sim_faults_test.cpp (damaged rows: unit label, also under ASan) and sim_faults_e2e_test.cpp
// (estimator behaviour: dropped frames, clock offset, start and motion; Release suite only).
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fault_injection.h"
#include "support/test_paths.h"

namespace dkvins::robustness {

// Parameter: the config, the sliding window or the MSCKF back-end (issue 20).
class SimFaults : public ::testing::TestWithParam<std::string> {
 protected:
  bool Msckf() const { return GetParam().find("msckf") != std::string::npos; }
  // An ATE bound near the value measured for this back-end (deterministic runs; Release and ASan
  // give the same figures): twice the measured value plus 1 mm, so that a 3x regression fails.
  double Bound(double measured_sliding_window_m, double measured_msckf_m) const {
    return 2.0 * (Msckf() ? measured_msckf_m : measured_sliding_window_m) + 0.001;
  }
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
  void ExpectGood(const Trajectory& est, double a, double b, double min_coverage, double max_ate) {
    const double cov = Coverage(est, frames_, T(a), T(b));
    const double ate = AteRmse(est, gt_, T(a), T(b));
    std::cout << "  [" << a << ", " << b << ") s: coverage " << cov << ", ATE " << ate << " m (bound " << max_ate
              << ")\n";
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

inline const auto kSimFaultBackends =
    ::testing::Values("configs/euroc/stereo_imu.yaml", "configs/euroc/stereo_imu_msckf.yaml");
inline std::string SimFaultBackendName(const ::testing::TestParamInfo<std::string>& i) {
  return i.param.find("msckf") != std::string::npos ? "msckf" : "sliding_window";
}

}  // namespace dkvins::robustness
