// Online time offset on real data: the 30 s of real V1_01 feature tracks + IMU
// (../shared/data/euroc_v101_eqvio_30s), camera rows shifted by +20 ms in a copy of the csv.
// EuRoC is hardware-synchronized, so the estimate on the shifted copy must be the unshifted
// run's estimate minus 20 ms (within 1 ms), and the ATE stay within 1.2x of the unshifted run with
// td off.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

const char* kTracks = "data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv";
const char* kGroundTruth = "data/euroc_groundtruth/V1_01_easy_original.txt";

// Copy of the track csv with t_abs of every vision_feature row moved by shift_s.
std::string ShiftedCopy(double shift_s) {
  std::ifstream in(test::SharedDir() / kTracks);
  const auto path = test::ScratchDir() / "eqvio_shifted.csv";
  std::ofstream out(path);
  std::string line;
  std::getline(in, line);
  out << line << "\n";
  std::vector<std::string> cols;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  const size_t it = std::find(cols.begin(), cols.end(), "t_abs") - cols.begin();
  const size_t ir = std::find(cols.begin(), cols.end(), "row_type") - cols.begin();
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    if (line.back() == ',') f.push_back("");
    if (f.size() > std::max(it, ir) && f[ir] == "vision_feature" && !f[it].empty()) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.9f", std::stod(f[it]) + shift_s);
      f[it] = buf;
    }
    for (size_t k = 0; k < f.size(); ++k) out << (k ? "," : "") << f[k];
    out << "\n";
  }
  return path.string();
}

struct RealRun {
  double td_s = 0, ate_m = 0;
};

RealRun RunTracks(const std::string& csv, bool estimate_td) {
  auto config = pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc/mono_imu.yaml").string());
  config.estimator.estimate_td = estimate_td;
  auto source = pipeline::OpenFrameSource(csv);
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(*source, config, ro);
  const Trajectory gt = io::ReadTumTrajectory((test::SharedDir() / kGroundTruth).string());
  RealRun out;
  out.ate_m = eval::ComputeAte(r.trajectory, gt, eval::EvalOptions{}).stats.rmse;
  out.td_s = r.stats.estimator.calibration.td_s;
  return out;
}

TEST(OnlineTimeOffsetReal, EqvioTracksShiftedBy20msGiveTheUnshiftedOffsetMinus20ms) {
  DKVINS_REQUIRE_SHARED(kTracks);
  DKVINS_REQUIRE_SHARED(kGroundTruth);
  const RealRun base = RunTracks((test::SharedDir() / kTracks).string(), false);
  const RealRun unshifted = RunTracks((test::SharedDir() / kTracks).string(), true);
  const RealRun shifted = RunTracks(ShiftedCopy(0.020), true);
  std::cout << "real V1_01 tracks: td unshifted " << unshifted.td_s * 1e3 << " ms, shifted +20 ms: "
            << shifted.td_s * 1e3 << " ms; ATE " << shifted.ate_m << " m (td off, unshifted: " << base.ate_m
            << " m, td on, unshifted: " << unshifted.ate_m << " m)\n";
  EXPECT_NEAR(shifted.td_s - unshifted.td_s, -0.020, 1e-3);
  EXPECT_LT(shifted.ate_m, 1.2 * base.ate_m);
}

}  // namespace
}  // namespace dkvins::pipeline
