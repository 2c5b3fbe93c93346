// dkvins_bench_vio: end-to-end VIO benchmark against the targets of the VIO issue.
//
// Fixed, seeded cases:
//   easy_{stereo_imu,mono_imu,stereo}, aggressive_stereo_imu  simulated sequences with images
//       (sim::WriteEurocSequence), cached in DATA_DIR/<sequence>_seed<seed>[_d<duration>]/ and
//       regenerated only when missing; ground truth = the simulator's.
//   micro_{stereo_imu,mono_imu,stereo}  ../shared/data/euroc_v101_micro (4.75 s, nearly static),
//       ground truth groundtruth_openvins.csv (vicon2gt); the table also gives the ground truth's
//       max distance from its start position, which bounds what the ATE can mean there.
//   eqvio_mono_imu  ../shared/data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv (30 s feature
//       tracks), evaluated against both V1_01 ground truths (ASL original and vicon2gt).
// Per case: ATE RMSE (SE3 alignment), ms/frame (median and p99 of total_per_frame), real-time
// factor (sequence duration / wall time of RunVio), peak memory (MiB, getrusage of a child process
// that runs that case alone: the benchmark re-executes itself once per case and repetition),
// resets, keyframes, and the targets with PASS/MISS. With --repeat N every number is the median
// over the N runs (of the per-run medians for the timings). Timings are informative only: nothing
// here asserts on them.
// --realtime RATE plays each case at RATE x the dataset's clock (as `dkvins run --realtime`): the
// system then waits for frames as on a robot instead of running flat out, so the stage times are
// those of an unloaded pipeline, and the table adds the latency (frame due -> pose out) and the
// frames dropped because the system was behind. The real-time factor is then the rate.
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/heap_tuning.h"
#include "core/error.h"
#include "core/sample_stats.h"
#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "learned/omp_wait.h"
#include "pipeline/frame_source.h"
#include "pipeline/stage_stats.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "sim/sim_options.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace dkvins::bench {
namespace {

constexpr double kMemoryTargetMB = 150.0;             // 10^6 bytes (issue 14)
constexpr double kMiB = 1024.0 * 1024.0;
constexpr double kSpeedTargetMs = 8.0;                // simulated cases, median per frame (issue 14)

struct GtRef {
  std::string label;  // how the table names it
  std::string path;
};

struct BenchCase {
  std::string name;       // e.g. easy_stereo_imu
  std::string sequence;   // easy | aggressive | micro | eqvio
  std::string mode;       // config file stem: stereo_imu | mono_imu | stereo
  bool simulated = false;
  std::string dataset;    // folder or .csv
  std::vector<GtRef> gts;
  double ate_target_m = -1;   // < 0: none
  double ms_target = -1;      // < 0: none
};

struct Settings {
  std::string cases;  // comma separated; empty = all
  double duration = 40.0;
  unsigned seed = 1;
  int repeat = 3;
  bool deterministic = false;
  double realtime = 0;  // > 0: real-time playback at this rate
  bool in_process = false;
  bool verbose = false;
  bool prepare_only = false;
  std::string json_out, markdown_out, save_dir;
  std::string data_dir = std::string(DKVINS_SOURCE_DIR) + "/build/bench_data";
  std::string shared_dir;
  std::string config_dir = std::string(DKVINS_SOURCE_DIR) + "/configs/euroc";
  std::string backend = "sliding_window";  // msckf: MODE_msckf.yaml, IMU cases only
  std::string config_file;  // one config for the cases of its estimator.mode (the others are dropped)
  // Child mode (internal): run one case once and write its result.
  std::string child_case, child_out;
};

std::string DefaultSharedDir() {
  if (const char* e = std::getenv("DKVINS_SHARED_DIR"); e && *e) return e;
  return std::string(DKVINS_SOURCE_DIR) + "/../shared";
}

std::string SimDir(const Settings& s, const std::string& sequence) {
  std::string d = fmt::format("{}/{}_seed{}", s.data_dir, sequence, s.seed);
  if (s.duration != 40.0) d += fmt::format("_d{:g}", s.duration);
  return d;
}

std::vector<BenchCase> AllCases(const Settings& s) {
  std::vector<BenchCase> v;
  const auto sim = [&](const std::string& seq, const std::string& mode, double ate) {
    BenchCase c;
    c.name = seq + "_" + mode;
    c.sequence = seq;
    c.mode = mode;
    c.simulated = true;
    c.dataset = SimDir(s, seq);
    c.gts = {{"simulator", c.dataset + "/mav0/state_groundtruth_estimate0/data.csv"}};
    c.ate_target_m = ate;
    v.push_back(c);
  };
  sim("easy", "stereo_imu", 0.01);
  sim("easy", "mono_imu", 0.03);
  sim("easy", "stereo", 0.05);
  sim("aggressive", "stereo_imu", 0.035);
  const std::string data = s.shared_dir + "/data";
  for (const std::string mode : {"stereo_imu", "mono_imu", "stereo"}) {
    BenchCase c;
    c.name = "micro_" + mode;
    c.sequence = "micro";
    c.mode = mode;
    c.dataset = data + "/euroc_v101_micro";
    c.gts = {{"vicon2gt (groundtruth_openvins.csv)",
              c.dataset + "/mav0/state_groundtruth_estimate0/groundtruth_openvins.csv"}};
    v.push_back(c);
  }
  BenchCase e;
  e.name = "eqvio_mono_imu";
  e.sequence = "eqvio";
  e.mode = "mono_imu";
  e.dataset = data + "/euroc_v101_eqvio_30s/eqvio_processed_30s.csv";
  e.gts = {{"ASL original (V1_01_easy_original.txt)", data + "/euroc_groundtruth/V1_01_easy_original.txt"},
           {"vicon2gt (V1_01_easy.txt)", data + "/euroc_groundtruth/V1_01_easy.txt"}};
  e.ate_target_m = 0.05;
  v.push_back(e);
  for (auto& c : v)
    if (c.simulated) c.ms_target = kSpeedTargetMs;
  if (s.backend == "msckf")  // the filter needs the IMU
    v.erase(std::remove_if(v.begin(), v.end(), [](const BenchCase& c) { return c.mode == "stereo"; }), v.end());
  if (!s.config_file.empty()) {
    const std::string mode = backend::ToString(pipeline::SystemConfig::LoadFile(s.config_file).estimator.mode);
    v.erase(std::remove_if(v.begin(), v.end(), [&](const BenchCase& c) { return c.mode != mode; }), v.end());
  }
  return v;
}

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ','))
    if (!tok.empty()) out.push_back(tok);
  return out;
}

// A token selects a case by its name or by its sequence ("easy" = all easy_* cases).
std::vector<BenchCase> SelectCases(const Settings& s) {
  const auto all = AllCases(s);
  if (s.cases.empty()) return all;
  std::vector<BenchCase> out;
  for (const auto& tok : SplitCommas(s.cases)) {
    bool found = false;
    for (const auto& c : all) {
      if (c.name != tok && c.sequence != tok) continue;
      found = true;
      if (std::none_of(out.begin(), out.end(), [&](const BenchCase& o) { return o.name == c.name; }))
        out.push_back(c);
    }
    if (!found) {
      std::string names;
      for (const auto& c : all) names += " " + c.name;
      throw ConfigError("--cases: unknown case '" + tok + "'; known:" + names + " (or a sequence: easy, aggressive, micro, eqvio)");
    }
  }
  return out;
}

// Simulates the sequence into a temporary folder and renames it, so a cached folder is complete.
void EnsureSimSequence(const Settings& s, const std::string& sequence) {
  const std::string dir = SimDir(s, sequence);
  if (fs::is_directory(dir + "/mav0")) return;
  sim::SimOptions so;
  so.trajectory = sim::ParseTrajectoryKind(sequence);
  so.duration_s = s.duration;
  so.seed = s.seed;
  so.progress = false;
  const std::string tmp = dir + fmt::format(".tmp{}", ::getpid());
  std::cout << fmt::format("simulating {:g} s of '{}' (seed {}) into {} ...", s.duration, sequence, s.seed, dir)
            << std::flush;
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const auto t0 = std::chrono::steady_clock::now();
  const sim::WriteSummary w = sim::WriteEurocSequence(so, tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);
  if (ec) {
    fs::remove_all(tmp);
    if (!fs::is_directory(dir + "/mav0")) throw DataError(dir + ": cannot move the simulated sequence there: " + ec.message());
  }
  std::cout << fmt::format(" {} frames in {:.0f} s\n", w.num_frames,
                           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

// Passes frames through and remembers the first and last frame stamps.
class SpanRecorder : public pipeline::FrameSource {
 public:
  explicit SpanRecorder(pipeline::FrameSource& inner) : inner_(inner) {}
  bool Next(pipeline::FrameInput* out) override {
    if (!inner_.Next(out)) return false;
    if (first_ < 0) first_ = out->t;
    last_ = out->t;
    return true;
  }
  int size() const override { return inner_.size(); }
  const std::vector<CameraCalibration>& cameras() const override { return inner_.cameras(); }
  const ImuNoise& imu_noise() const override { return inner_.imu_noise(); }
  bool has_imu() const override { return inner_.has_imu(); }
  Timestamp first() const { return first_; }
  Timestamp last() const { return last_; }

 private:
  pipeline::FrameSource& inner_;
  Timestamp first_ = -1, last_ = -1;
};

// Max distance of the ground truth from its first pose within [t0, t1].
double MaxDistanceFromStart(const Trajectory& gt, Timestamp t0, Timestamp t1) {
  const StampedPose* start = nullptr;
  double d = 0;
  for (const auto& p : gt) {
    if (p.t < t0 || p.t > t1) continue;
    if (!start) start = &p;
    d = std::max(d, (p.T_W_B.t() - start->T_W_B.t()).norm());
  }
  return start ? d : -1.0;
}

// Runs one case once (in this process) and returns its numbers.
json RunCaseOnce(const Settings& s, const BenchCase& c) {
  json r;
  r["case"] = c.name;
  const std::string suffix = s.backend == "msckf" ? "_msckf" : "";
  const pipeline::SystemConfig config = pipeline::SystemConfig::LoadFile(
      s.config_file.empty() ? s.config_dir + "/" + c.mode + suffix + ".yaml" : s.config_file);
  auto source = pipeline::OpenFrameSource(c.dataset);
  SpanRecorder rec(*source);
  pipeline::RunOptions ro;
  ro.deterministic = s.deterministic;
  ro.realtime_rate = s.realtime;
  if (!s.save_dir.empty()) ro.out_dir = fmt::format("{}/{}_{}", s.save_dir, c.name, ::getpid());
  const auto t0 = std::chrono::steady_clock::now();
  const pipeline::RunResult res = pipeline::RunVio(rec, config, ro);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const pipeline::RunStats& st = res.stats;
  const double seq_s = rec.first() >= 0 ? ToSeconds(rec.last() - rec.first()) : 0.0;
  r["frames"] = st.counters.frames;
  r["frames_with_estimate"] = st.frames_with_estimate;
  r["sequence_s"] = seq_s;
  r["wall_s"] = wall_s;
  r["real_time_factor"] = wall_s > 0 ? seq_s / wall_s : 0.0;
  r["ms_median"] = st.timing.total_per_frame.median;
  r["ms_p99"] = st.timing.total_per_frame.p99;
  if (s.realtime > 0) {
    r["latency_ms_median"] = Median(st.counters.latency_ms);
    r["latency_ms_p99"] = Percentile(st.counters.latency_ms, 0.99);
    r["frames_dropped"] = st.counters.realtime_dropped;
  }
  // Means of the stages (the real-time factor follows the mean; descriptor frames make medians lie).
  auto mean = [](const std::optional<pipeline::TimingSummary>& t) { return t ? t->mean : 0.0; };
  r["stage_mean_ms"] = {{"tracking", st.timing.tracking.mean},
                        {"frontend_extract", mean(st.timing.frontend_extract)},
                        {"frontend_match", mean(st.timing.frontend_match)},
                        {"frontend_geometry", mean(st.timing.frontend_geometry)},
                        {"estimator", st.timing.estimator_per_frame.mean}};
  r["resets"] = st.estimator.resets;
  r["keyframes"] = st.keyframes;
  r["init_method"] = st.estimator.init_method;
  r["peak_memory_mib_self"] = PeakRssMiB();
  json ates = json::array();
  for (const auto& g : c.gts) {
    json a;
    a["gt"] = g.label;
    a["gt_path"] = g.path;
    try {
      const Trajectory gt = io::ReadTrajectoryAuto(g.path);
      a["gt_max_dist_from_start_m"] = MaxDistanceFromStart(gt, rec.first(), rec.last());
      if (res.trajectory.size() < 3) throw DataError("only " + std::to_string(res.trajectory.size()) + " estimated poses");
      eval::EvalOptions eo;
      eo.alignment = eval::Alignment::kSE3;
      const eval::AteResult ate = eval::ComputeAte(res.trajectory, gt, eo);
      a["rmse_m"] = ate.stats.rmse;
      a["max_m"] = ate.stats.max;
      a["poses"] = ate.stats.count;
    } catch (const std::exception& e) {
      a["error"] = e.what();
    }
    ates.push_back(a);
  }
  r["ate"] = ates;
  r["ok"] = true;
  return r;
}

json ErrorResult(const std::string& name, const std::string& what) {
  return {{"case", name}, {"ok", false}, {"error", what}};
}

// Re-executes this binary with one case; the child's peak RSS comes from wait4's rusage.
json RunCaseInChild(const Settings& s, const BenchCase& c, int rep) {
  const std::string stem = fmt::format("{}/dkvins_bench_{}_{}_{}", fs::temp_directory_path().string(), ::getpid(), c.name, rep);
  const std::string out = stem + ".json", log = stem + ".log";
  std::vector<std::string> args = {"dkvins_bench_vio", "--child-case", c.name, "--child-out", out,
                                   "--duration", fmt::format("{}", s.duration), "--seed", std::to_string(s.seed),
                                   "--data-dir", s.data_dir, "--shared-dir", s.shared_dir,
                                   "--config-dir", s.config_dir, "--backend", s.backend};
  if (!s.config_file.empty()) args.insert(args.end(), {"--config", s.config_file});
  if (s.deterministic) args.push_back("--deterministic");
  if (s.realtime > 0) args.insert(args.end(), {"--realtime", fmt::format("{}", s.realtime)});
  if (!s.save_dir.empty()) args.insert(args.end(), {"--save", s.save_dir});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout << std::flush;
  const pid_t pid = ::fork();
  if (pid < 0) return ErrorResult(c.name, "fork failed");
  if (pid == 0) {
    if (!s.verbose) {
      if (FILE* f = std::freopen(log.c_str(), "w", stdout)) (void)f;
      ::dup2(::fileno(stdout), ::fileno(stderr));
    }
    ::execv("/proc/self/exe", argv.data());
    std::_Exit(127);
  }
  int status = 0;
  rusage ru{};
  ::wait4(pid, &status, 0, &ru);
  json r;
  std::ifstream f(out);
  if (f) {
    try {
      f >> r;
    } catch (const std::exception& e) {
      r = ErrorResult(c.name, std::string("unreadable child result: ") + e.what());
    }
  } else {
    r = ErrorResult(c.name, WIFSIGNALED(status) ? fmt::format("child killed by signal {}", WTERMSIG(status))
                                                : fmt::format("child exited with status {}", WEXITSTATUS(status)));
  }
  if (!r.value("ok", false) && !s.verbose) r["log"] = log;
  else fs::remove(log);
  fs::remove(out);
  r["peak_memory_mib"] = ru.ru_maxrss / 1024.0;  // Linux: KiB
  // CPU time of the whole child (loading, tracking, estimator, evaluation) per frame: less
  // sensitive to other processes on the machine than the wall-clock stage times.
  const double cpu_s = ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  if (r.value("ok", false) && r["frames"].get<int>() > 0) r["cpu_ms_per_frame"] = 1000.0 * cpu_s / r["frames"].get<int>();
  return r;
}

// Median over the successful runs of a numeric field (or of ate[k].rmse_m when gt >= 0).
double MedianOf(const std::vector<json>& runs, const std::string& key, int gt = -1) {
  std::vector<double> v;
  for (const auto& r : runs) {
    if (!r.value("ok", false)) continue;
    const json& src = gt >= 0 ? r["ate"][gt] : r;
    if (src.contains(key) && src[key].is_number()) v.push_back(src[key].get<double>());
  }
  return Median(v);
}

std::string Verdict(bool pass) { return pass ? "PASS" : "MISS"; }

struct Row {
  std::vector<std::string> cells;
  int misses = 0;
  bool error = false;
};

const std::vector<std::string> kHeader = {"case",          "ground truth",    "frames", "ATE rmse [cm]", "ATE target",
                                          "ms/frame med",  "ms/frame p99",    "speed target", "CPU ms/frame", "RTF",
                                          "peak [MiB]",    "mem target",      "resets", "KFs",
                                          "GT max dist from start [m]", "latency med / p99 [ms]", "dropped"};

// Aggregates the runs of one case into rows (one per ground truth) and a JSON summary.
std::vector<Row> Summarize(const BenchCase& c, const std::vector<json>& runs, json* summary) {
  int ok = 0;
  std::string err;
  for (const auto& r : runs) {
    if (r.value("ok", false)) ++ok;
    else if (err.empty()) err = r.value("error", std::string("?")) + (r.contains("log") ? " (log: " + r["log"].get<std::string>() + ")" : "");
  }
  json& j = *summary;
  j["case"] = c.name;
  j["mode"] = c.mode;
  j["dataset"] = c.dataset;
  j["runs"] = runs;
  j["successful_runs"] = ok;
  std::vector<Row> rows;
  if (ok == 0) {
    Row row;
    const bool skipped = runs.size() == 1 && runs.front().value("skipped", false);
    row.error = !skipped;
    row.cells = {c.name, "-", "-", (skipped ? "SKIPPED: " : "ERROR: ") + err};
    row.cells.resize(kHeader.size(), "-");
    j["error"] = err;
    return {row};
  }
  const double ms_med = MedianOf(runs, "ms_median"), ms_p99 = MedianOf(runs, "ms_p99");
  const double rtf = MedianOf(runs, "real_time_factor"), mem = MedianOf(runs, "peak_memory_mib");
  const double cpu_ms = MedianOf(runs, "cpu_ms_per_frame");
  const double resets = MedianOf(runs, "resets"), kfs = MedianOf(runs, "keyframes"), frames = MedianOf(runs, "frames");
  const double lat_med = MedianOf(runs, "latency_ms_median"), lat_p99 = MedianOf(runs, "latency_ms_p99");
  const double dropped = MedianOf(runs, "frames_dropped");
  const bool mem_pass = mem * kMiB / 1e6 <= kMemoryTargetMB;
  j["median"] = {{"ms_median", ms_med}, {"ms_p99", ms_p99}, {"real_time_factor", rtf}, {"peak_memory_mib", mem},
                 {"cpu_ms_per_frame", std::isnan(cpu_ms) ? json(nullptr) : json(cpu_ms)},
                 {"resets", resets}, {"keyframes", kfs}, {"frames", frames}};
  if (!std::isnan(lat_med))
    j["median"].update({{"latency_ms_median", lat_med}, {"latency_ms_p99", lat_p99}, {"frames_dropped", dropped}});
  j["targets"] = {{"ate_m", c.ate_target_m}, {"ms_median", c.ms_target}, {"memory_mb", kMemoryTargetMB}};
  j["verdict"] = json::object();
  j["verdict"]["memory"] = Verdict(mem_pass);
  std::string speed = "-";
  int speed_miss = 0;
  if (c.ms_target > 0) {
    const bool p = ms_med <= c.ms_target;
    speed = fmt::format("<= {:g} {}", c.ms_target, Verdict(p));
    j["verdict"]["speed"] = Verdict(p);
    speed_miss = !p;
  }
  json ate_med = json::array();
  for (size_t g = 0; g < c.gts.size(); ++g) {
    Row row;
    const double ate = MedianOf(runs, "rmse_m", static_cast<int>(g));
    const double extent = MedianOf(runs, "gt_max_dist_from_start_m", static_cast<int>(g));
    std::string ate_cell = std::isnan(ate) ? "n/a" : fmt::format("{:.2f}", 100 * ate);
    if (std::isnan(ate)) {
      for (const auto& r : runs)
        if (r.value("ok", false) && r["ate"][g].contains("error")) {
          ate_cell = "n/a (" + r["ate"][g]["error"].get<std::string>() + ")";
          break;
        }
    }
    std::string ate_target = "-";
    int ate_miss = 0;
    if (c.ate_target_m > 0) {
      const bool p = !std::isnan(ate) && ate <= c.ate_target_m;
      ate_target = fmt::format("<= {:g} {}", 100 * c.ate_target_m, Verdict(p));
      ate_miss = !p;
    }
    ate_med.push_back({{"gt", c.gts[g].label}, {"rmse_m", std::isnan(ate) ? json(nullptr) : json(ate)},
                       {"verdict", c.ate_target_m > 0 ? json(Verdict(!ate_miss)) : json(nullptr)},
                       {"gt_max_dist_from_start_m", extent}});
    row.misses = ate_miss + speed_miss + !mem_pass;
    row.cells = {c.name,
                 c.gts[g].label,
                 fmt::format("{:.0f}", frames),
                 ate_cell,
                 ate_target,
                 fmt::format("{:.2f}", ms_med),
                 fmt::format("{:.2f}", ms_p99),
                 speed,
                 std::isnan(cpu_ms) ? "n/a" : fmt::format("{:.2f}", cpu_ms),
                 fmt::format("{:.2f}", rtf),
                 fmt::format("{:.1f}", mem),
                 fmt::format("<= {:.0f} MB {}", kMemoryTargetMB, Verdict(mem_pass)),
                 fmt::format("{:.0f}", resets),
                 fmt::format("{:.0f}", kfs),
                 std::isnan(extent) || extent < 0 ? "n/a" : fmt::format("{:.3f}", extent),
                 std::isnan(lat_med) ? "-" : fmt::format("{:.2f} / {:.2f}", lat_med, lat_p99),
                 std::isnan(dropped) ? "-" : fmt::format("{:.0f}", dropped)};
    if (ok < static_cast<int>(runs.size())) row.cells[0] += fmt::format(" ({}/{} runs ok)", ok, runs.size());
    rows.push_back(row);
  }
  j["median"]["ate"] = ate_med;
  return rows;
}

std::string TextTable(const std::vector<Row>& rows) {
  std::vector<size_t> w(kHeader.size());
  for (size_t k = 0; k < kHeader.size(); ++k) w[k] = kHeader[k].size();
  for (const auto& r : rows)
    for (size_t k = 0; k < r.cells.size(); ++k) w[k] = std::max(w[k], r.cells[k].size());
  std::string out;
  const auto line = [&](const std::vector<std::string>& cells) {
    for (size_t k = 0; k < cells.size(); ++k) out += fmt::format("{:<{}}{}", cells[k], w[k], k + 1 < cells.size() ? "  " : "\n");
  };
  line(kHeader);
  std::vector<std::string> dashes;
  for (size_t k = 0; k < w.size(); ++k) dashes.push_back(std::string(w[k], '-'));
  line(dashes);
  for (const auto& r : rows) line(r.cells);
  return out;
}

std::string MarkdownTable(const std::vector<Row>& rows) {
  std::string out = "|";
  for (const auto& h : kHeader) out += " " + h + " |";
  out += "\n|";
  for (size_t k = 0; k < kHeader.size(); ++k) out += "---|";
  out += "\n";
  for (const auto& r : rows) {
    out += "|";
    for (const auto& c : r.cells) out += " " + c + " |";
    out += "\n";
  }
  return out;
}

std::string MachineNote() {
  std::string load = "?";
  if (std::ifstream f("/proc/loadavg"); f) std::getline(f, load);
  return fmt::format("{} hardware threads, load average {}", std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN)), load);
}

// The source revision (at run time; the binary may be older than uncommitted edits in src/).
std::string SourceRevision() {
  const auto run = [](const std::string& cmd) {
    std::string out;
    if (FILE* p = ::popen(cmd.c_str(), "r")) {
      char buf[256];
      while (std::fgets(buf, sizeof buf, p)) out += buf;
      ::pclose(p);
    }
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    return out;
  };
  const std::string dir = DKVINS_SOURCE_DIR;
  std::string rev = run("git -C '" + dir + "' rev-parse --short HEAD 2>/dev/null");
  if (rev.empty()) return "unknown";
  if (!run("git -C '" + dir + "' status --porcelain -- src apps configs 2>/dev/null").empty())
    rev += " + uncommitted changes in src/apps/configs";
  return rev;
}

int RunChild(const Settings& s) {
  json r;
  try {
    const auto cases = AllCases(s);
    const auto it = std::find_if(cases.begin(), cases.end(), [&](const BenchCase& c) { return c.name == s.child_case; });
    if (it == cases.end()) throw ConfigError("unknown case " + s.child_case);
    r = RunCaseOnce(s, *it);
  } catch (const std::exception& e) {
    r = ErrorResult(s.child_case, e.what());
  }
  std::ofstream f(s.child_out);
  f << r.dump(2) << "\n";
  return f ? 0 : 1;
}

int Main(int argc, char** argv) {
  Settings s;
  s.shared_dir = DefaultSharedDir();
  CLI::App app{"dkvins VIO benchmark: ATE, ms/frame, real-time factor, peak memory vs the VIO issue's targets"};
  app.add_option("--cases", s.cases, "comma-separated cases or sequences (default: all)");
  app.add_option("--duration", s.duration, "simulated seconds")->capture_default_str();
  app.add_option("--seed", s.seed, "simulation seed")->capture_default_str();
  app.add_option("--repeat", s.repeat, "runs per case (medians are reported)")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_flag("--deterministic", s.deterministic, "single-threaded, iteration-bounded runs");
  app.add_option("--realtime", s.realtime,
                 "play each case at this rate x the dataset's clock (threaded; adds latency and dropped frames)")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", s.json_out, "write all results as JSON");
  app.add_option("--markdown", s.markdown_out, "write the table as Markdown");
  app.add_option("--data-dir", s.data_dir, "cache of simulated sequences")->capture_default_str();
  app.add_option("--shared-dir", s.shared_dir, "the shared folder holding data/ (default $DKVINS_SHARED_DIR or ../shared)")
      ->capture_default_str();
  app.add_option("--config-dir", s.config_dir, "folder of {stereo_imu,mono_imu,stereo}.yaml")->capture_default_str();
  app.add_option("--config", s.config_file,
                 "one config for the cases of its estimator.mode, the others dropped (e.g. configs/euroc/stereo_imu_xfeat.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--backend", s.backend, "sliding_window, or msckf (configs MODE_msckf.yaml; IMU cases only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"sliding_window", "msckf"}));
  app.add_option("--save", s.save_dir, "keep each run's trajectory.tum/keyframes.tum/stats.json under this folder");
  app.add_flag("--in-process", s.in_process, "run all cases in this process (peak memory is then cumulative)");
  app.add_flag("--verbose", s.verbose, "show the runs' logs");
  app.add_flag("--prepare", s.prepare_only, "only simulate the missing sequences of the selected cases, then exit");
  app.add_option("--child-case", s.child_case)->group("");
  app.add_option("--child-out", s.child_out)->group("");
  CLI11_PARSE(app, argc, argv);
  if (!s.child_case.empty()) return RunChild(s);
  if (!(s.duration > 0)) throw ConfigError("--duration must be > 0");
  if (s.realtime > 0 && s.deterministic) throw ConfigError("--realtime and --deterministic exclude each other");

  const auto cases = SelectCases(s);
  if (s.prepare_only) {
    for (const auto& c : cases)
      if (c.simulated) EnsureSimSequence(s, c.sequence);
    return 0;
  }
  std::vector<Row> rows;
  json all = json::object();
  std::string command = "dkvins_bench_vio";
  for (int k = 1; k < argc; ++k) command += std::string(" ") + argv[k];
  all["command"] = command;
  all["settings"] = {{"duration_s", s.duration}, {"seed", s.seed}, {"repeat", s.repeat},
                     {"deterministic", s.deterministic}, {"realtime_rate", s.realtime}, {"in_process", s.in_process}};
  all["machine"] = MachineNote();
  const std::string revision = SourceRevision();
  all["revision"] = revision;
  all["cases"] = json::array();
  int errors = 0, misses = 0;
  for (const auto& c : cases) {
    std::vector<json> runs;
    if (c.simulated) {
      try {
        EnsureSimSequence(s, c.sequence);
      } catch (const std::exception& e) {
        runs.push_back(ErrorResult(c.name, e.what()));
      }
    } else if (!fs::exists(c.dataset)) {
      json r = ErrorResult(c.name, "absent: " + c.dataset);
      r["skipped"] = true;
      runs.push_back(r);
    }
    const bool skip = !runs.empty();  // no data
    for (int rep = 0; !skip && rep < s.repeat; ++rep) {
      std::cout << fmt::format("[{}] run {}/{} ...", c.name, rep + 1, s.repeat) << std::flush;
      json r;
      if (s.in_process) {
        try {
          r = RunCaseOnce(s, c);
        } catch (const std::exception& e) {
          r = ErrorResult(c.name, e.what());
        }
        r["peak_memory_mib"] = PeakRssMiB();
      } else {
        r = RunCaseInChild(s, c, rep);
      }
      if (r.value("ok", false)) {
        const json& m = r["stage_mean_ms"];
        std::cout << fmt::format(
            " {:.1f} s wall, {:.2f} ms/frame median, RTF {:.2f}; means: tracking {:.1f} ms (extract {:.1f}, match {:.1f}, "
            "geometry {:.1f}), estimator {:.1f} ms\n",
            r["wall_s"].get<double>(), r["ms_median"].get<double>(), r["real_time_factor"].get<double>(),
            m["tracking"].get<double>(), m["frontend_extract"].get<double>(), m["frontend_match"].get<double>(),
            m["frontend_geometry"].get<double>(), m["estimator"].get<double>());
      }
      else
        std::cout << " error: " << r.value("error", std::string("?")) << "\n";
      runs.push_back(r);
    }
    json summary;
    for (auto& row : Summarize(c, runs, &summary)) {
      errors += row.error;
      misses += row.misses;
      rows.push_back(row);
    }
    all["cases"].push_back(summary);
  }

  const std::string table = TextTable(rows);
  std::cout << "\n" << table;
  const std::string note = fmt::format(
      "{} run(s) per case, medians; {}; {}; ATE: SE3-aligned RMSE; ms/frame: total_per_frame (tracking + "
      "estimator, wall clock); CPU ms/frame: user+system CPU time of the case's child process / frames (all "
      "threads, loading included); RTF = sequence duration / wall time; {}. "
      "Source: {}. Machine: {}. Timings are noisy on a shared machine.",
      s.repeat,
      s.deterministic ? "deterministic"
      : s.realtime > 0 ? fmt::format("threaded, real-time playback at {:g}x (latency: frame due -> pose out)", s.realtime)
                       : "threaded, flat out",
      fmt::format("simulated {:g} s, seed {}", s.duration, s.seed),
      s.in_process ? "peak memory: ru_maxrss of this one process (cumulative over the cases so far)"
                   : "peak memory: ru_maxrss of a child process running that case alone",
      revision, MachineNote());
  std::cout << "\n" << note << "\n" << fmt::format("{} target miss(es), {} case error(s)\n", misses, errors);
  all["note"] = note;
  if (!s.json_out.empty()) {
    std::ofstream f(s.json_out);
    f << all.dump(2) << "\n";
    if (!f) throw DataError(s.json_out + ": cannot write");
  }
  if (!s.markdown_out.empty()) {
    std::ofstream f(s.markdown_out);
    f << "# dkvins VIO benchmark\n\n`" << command << "`\n\n" << MarkdownTable(rows) << "\n" << note << "\n";
    if (!f) throw DataError(s.markdown_out + ": cannot write");
  }
  return errors ? 1 : 0;
}

}  // namespace
}  // namespace dkvins::bench

int main(int argc, char** argv) {
  dkvins::learned::RestartWithPassiveOmpWait(argv);  // as the dkvins CLI (learned/omp_wait.h); children inherit it
  dkvins::KeepFreedMemoryInHeap();  // as the dkvins CLI: the same allocator behaviour as a real run
  try {
    return dkvins::bench::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "dkvins_bench_vio: " << e.what() << "\n";
    return 2;
  }
}
