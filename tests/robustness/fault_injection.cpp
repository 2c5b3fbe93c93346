#include "fault_injection.h"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "sim/feature_sim.h"
#include "support/test_paths.h"

namespace dkvins::robustness {

sim::SimOptions DefaultSimOptions() {
  sim::SimOptions o;
  o.trajectory = sim::TrajectoryKind::kEasy;
  o.duration_s = 10;
  o.seed = 3;
  o.num_landmarks = 700;
  o.progress = false;
  return o;
}

void WriteSimSequence(const sim::SimOptions& o, const fs::path& dir) {
  sim::WriteFeatureSequence(sim::SimulateFeatures(o), dir.string());
}

void CopyMicroEuroc(const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy(test::SharedDir() / "data/euroc_v101_micro/mav0", dir / "mav0", fs::copy_options::recursive);
  // The shared files are read-only; the copies must be writable to be damaged.
  for (const auto& e : fs::recursive_directory_iterator(dir))
    fs::permissions(e.path(), fs::perms::owner_write, fs::perm_options::add);
}

std::vector<std::string> ReadLines(const fs::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in.good()) << p;
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(in, l)) lines.push_back(l);
  return lines;
}

void WriteLines(const fs::path& p, const std::vector<std::string>& lines) {
  std::ofstream out(p, std::ios::trunc);
  for (const auto& l : lines) out << l << "\n";
  ASSERT_TRUE(out.good()) << p;
}

static long long StampOf(const std::string& line) { return std::atoll(line.c_str()); }

void EditCsv(const fs::path& p, const std::function<bool(std::string&, long long)>& edit) {
  std::vector<std::string> out;
  for (std::string l : ReadLines(p)) {
    if (l.empty() || l[0] == '#') {
      out.push_back(l);
      continue;
    }
    if (edit(l, StampOf(l))) out.push_back(l);
  }
  WriteLines(p, out);
}

long long FirstStamp(const fs::path& csv) {
  for (const auto& l : ReadLines(csv))
    if (!l.empty() && l[0] != '#') return StampOf(l);
  return 0;
}

std::string WithStamp(const std::string& line, long long stamp) {
  return std::to_string(stamp) + line.substr(line.find(','));
}

std::string WithField(const std::string& line, size_t col, const std::string& value) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  if (col < f.size()) f[col] = value;
  std::string r;
  for (size_t i = 0; i < f.size(); ++i) r += (i ? "," : "") + f[i];
  return r;
}

std::string CliResult::Describe() const {
  return "exit " + std::to_string(exit_code) + (crashed ? " (killed by a signal)" : "") + "\n--- stdout\n" + out +
         "--- stderr (last 3000 chars)\n" + (err.size() > 3000 ? err.substr(err.size() - 3000) : err);
}

static std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

static std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CliResult RunDkvins(const std::vector<std::string>& args, const fs::path& log_dir) {
  fs::create_directories(log_dir);
  std::string cmd = Quote((test::BinaryDir() / "dkvins").string());
  for (const auto& a : args) cmd += " " + Quote(a);
  cmd += " > " + Quote((log_dir / "stdout.txt").string()) + " 2> " + Quote((log_dir / "stderr.txt").string());
  const int status = std::system(cmd.c_str());
  CliResult r;
  if (status != -1 && WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
    // The shell reports a child killed by signal N as 128 + N.
    r.crashed = r.exit_code > 128;
  } else {
    r.crashed = true;
  }
  r.out = Slurp(log_dir / "stdout.txt");
  r.err = Slurp(log_dir / "stderr.txt");
  return r;
}

CliResult RunPipeline(const fs::path& dataset, const fs::path& out, const std::string& config, const fs::path& logs) {
  const fs::path cfg = fs::path(config).is_absolute() ? fs::path(config) : test::SourceDir() / config;
  return RunDkvins({"run", "--dataset", dataset.string(), "--config", cfg.string(), "--out", out.string(),
                    "--no-progress", "--deterministic", "--overwrite"},
                   logs.empty() ? out.parent_path() / (out.filename().string() + "_logs") : logs);
}

Trajectory ReadFiniteTrajectory(const fs::path& tum) {
  Trajectory t = io::ReadTumTrajectory(tum.string());
  for (const auto& p : t) {
    EXPECT_TRUE(p.T_W_B.t().allFinite() && p.T_W_B.so3().coeffs().allFinite()) << tum << " at " << p.t;
    if (!p.T_W_B.t().allFinite()) break;
  }
  // The reader drops NaN rows with a warning: count the text rows too.
  size_t rows = 0;
  for (const auto& l : ReadLines(tum)) rows += !l.empty() && l[0] != '#';
  EXPECT_EQ(rows, t.size()) << tum << ": some rows are not finite numbers";
  return t;
}

Trajectory Between(const Trajectory& traj, long long t0, long long t1) {
  Trajectory r;
  for (const auto& p : traj)
    if (p.t >= t0 && p.t < t1) r.push_back(p);
  return r;
}

double Coverage(const Trajectory& est, const std::vector<long long>& frames, long long t0, long long t1) {
  int n = 0, hit = 0;
  for (long long f : frames) {
    if (f < t0 || f >= t1) continue;
    ++n;
    auto it = std::lower_bound(est.begin(), est.end(), f - 1'000'000,
                               [](const StampedPose& p, long long t) { return p.t < t; });
    hit += it != est.end() && std::llabs(it->t - f) <= 1'000'000;
  }
  return n ? double(hit) / n : 0.0;
}

double AteRmse(const Trajectory& est, const Trajectory& gt, long long t0, long long t1) {
  const Trajectory part = Between(est, t0, t1);
  if (part.size() < 3) return 1e9;
  eval::EvalOptions eo;
  eo.alignment = eval::Alignment::kSE3;
  return eval::ComputeAte(part, gt, eo).stats.rmse;
}

std::vector<long long> FrameStamps(const fs::path& mav0) {
  std::set<long long> s;
  fs::path csv = mav0 / "features0/data.csv";
  if (!fs::exists(csv)) csv = mav0 / "cam0/data.csv";
  for (const auto& l : ReadLines(csv))
    if (!l.empty() && l[0] != '#') s.insert(StampOf(l));
  return {s.begin(), s.end()};
}

Trajectory GroundTruth(const fs::path& mav0) {
  fs::path p = mav0 / "state_groundtruth_estimate0/data.csv";
  if (!fs::exists(p)) p = mav0 / "state_groundtruth_estimate0/groundtruth_openvins.csv";
  return io::ReadEurocTrajectory(p.string());
}


}  // namespace dkvins::robustness
