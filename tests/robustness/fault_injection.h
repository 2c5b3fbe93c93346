// Helpers of the fault-injection suite: build a clean sequence (simulated or the real EuRoC
// slice), damage a copy of it, run the real CLI on it and check what came out.
#pragma once
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/trajectory.h"
#include "sim/sim_options.h"

namespace dkvins::robustness {
namespace fs = std::filesystem;

// ---- inputs ----
// The suite's simulated sequence: easy trajectory, 10 s, 1 s static start, feature level
// (mav0/features0 + imu0 + ground truth), written by the sim library into `dir`.
sim::SimOptions DefaultSimOptions();
void WriteSimSequence(const sim::SimOptions& o, const fs::path& dir);
// Copy of ../shared/data/euroc_v101_micro in `dir` (the test must DKVINS_REQUIRE_SHARED first).
void CopyMicroEuroc(const fs::path& dir);

// ---- damage ----
std::vector<std::string> ReadLines(const fs::path& p);
void WriteLines(const fs::path& p, const std::vector<std::string>& lines);
// Rewrites a csv: keep(fields-as-line, stamp_ns) -> false drops the row; edit may change the line.
// Comment lines (#) are kept.
void EditCsv(const fs::path& p, const std::function<bool(std::string& line, long long stamp)>& edit);
long long FirstStamp(const fs::path& csv);  // first data row's timestamp (ns)
// Replaces the leading timestamp of a csv line.
std::string WithStamp(const std::string& line, long long stamp);
// Replaces column `col` (0-based) of a csv line.
std::string WithField(const std::string& line, size_t col, const std::string& value);

// ---- run ----
struct CliResult {
  int exit_code = -1;
  bool crashed = false;  // killed by a signal (segfault, abort, sanitizer)
  std::string out, err;
  std::string Describe() const;  // for failure messages
};
// Runs `<build>/dkvins args...` (stdout/stderr captured through files in log_dir).
CliResult RunDkvins(const std::vector<std::string>& args, const fs::path& log_dir);
// `dkvins run --dataset D --config C --out O --no-progress --deterministic`
// stdout/stderr go to `logs` (default: OUT_logs next to OUT).
CliResult RunPipeline(const fs::path& dataset, const fs::path& out, const std::string& config = "configs/euroc/stereo_imu.yaml",
                      const fs::path& logs = {});

// ---- check ----
// Reads OUT/trajectory.tum; fails the test on any non-finite value.
Trajectory ReadFiniteTrajectory(const fs::path& tum);
// Estimates with stamps within 1 ms of the ground-truth frame stamps in [t0, t1).
Trajectory Between(const Trajectory& traj, long long t0, long long t1);
// Fraction of `frames` stamps in [t0, t1) that have an estimate (within 1 ms).
double Coverage(const Trajectory& est, const std::vector<long long>& frames, long long t0, long long t1);
// SE3-aligned ATE rmse of the estimates in [t0, t1) against gt (m).
double AteRmse(const Trajectory& est, const Trajectory& gt, long long t0, long long t1);
// Camera frame stamps of a sequence (features0 or cam0 data.csv).
std::vector<long long> FrameStamps(const fs::path& mav0);
Trajectory GroundTruth(const fs::path& mav0);


}  // namespace dkvins::robustness
