// Issue 23: a `dkvins run` that is stopped keeps what it computed. The real CLI runs on a short
// simulated sequence (feature level) and is stopped by SIGINT, SIGTERM, SIGKILL, --max-seconds
// and --until; what it leaves is checked against a full deterministic run of the same sequence.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "child_process.h"
#include "fault_injection.h"
#include "io/trajectory_io.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

// Pose lines (no comments) of a TUM file; a last line without '\n' (cut off) is left out.
std::vector<std::string> PoseLines(const fs::path& tum) {
  std::ifstream in(tum, std::ios::binary);
  const std::string text(std::istreambuf_iterator<char>(in), {});
  std::vector<std::string> lines;
  size_t start = 0;
  for (size_t nl = text.find('\n'); nl != std::string::npos; start = nl + 1, nl = text.find('\n', start))
    if (nl > start && text[start] != '#') lines.push_back(text.substr(start, nl - start));
  return lines;
}

nlohmann::json ReadStats(const fs::path& out) {
  std::ifstream in(out / "stats.json");
  EXPECT_TRUE(in.good()) << out / "stats.json" << " missing";
  if (!in) return nlohmann::json::object();
  return nlohmann::json::parse(in);  // throws (fails the test) on a half-written file
}

class InterruptRun : public ::testing::Test {
 protected:
  // Each test (one process under ctest) simulates the sequence; the full run is made on demand.
  void SetUp() override {
    dir_ = test::ScratchDir();
    sim::SimOptions o = DefaultSimOptions();
    o.duration_s = 6;
    o.num_landmarks = 500;
    WriteSimSequence(o, dir_ / "seq");
  }
  // Pose lines of a full deterministic run of the sequence.
  const std::vector<std::string>& Full() {
    if (full_.empty()) {
      const CliResult r = RunPipeline(dir_ / "seq", dir_ / "full");
      EXPECT_EQ(r.exit_code, 0) << r.Describe();
      full_ = PoseLines(dir_ / "full/trajectory.tum");
      EXPECT_GT(full_.size(), 100u);
      full_wall_s_ = ReadStats(dir_ / "full").value("wall_time_s", 0.0);
    }
    return full_;
  }

  std::vector<std::string> Args(const fs::path& out, bool deterministic = true) const {
    std::vector<std::string> a = {"run", "--dataset", (dir_ / "seq").string(), "--config",
                                  (test::SourceDir() / "configs/euroc/stereo_imu.yaml").string(), "--out",
                                  out.string(), "--no-progress"};
    if (deterministic) a.push_back("--deterministic");
    return a;
  }
  // The poses of `lines` are the first poses of the full run, bit for bit.
  void ExpectPrefixOfFullRun(const std::vector<std::string>& lines) {
    const std::vector<std::string>& full = Full();
    ASSERT_LE(lines.size(), full.size());
    for (size_t i = 0; i < lines.size(); ++i) ASSERT_EQ(lines[i], full[i]) << "pose " << i << " differs";
  }
  // Starts a run, waits until it has streamed `min_poses` poses, sends `sig`, reaps it. Returns
  // the exit status; *seen: the pose lines read just before the signal.
  int StopWithSignal(const fs::path& out, int sig, bool deterministic, std::vector<std::string>* seen,
                     size_t min_poses = 20) {
    DkvinsChild child(Args(out, deterministic), out.string() + "_logs");
    EXPECT_TRUE(child.started());
    const bool mid_run = child.RunningUntil([&] { return PoseLines(out / "trajectory.tum").size() >= min_poses; });
    *seen = PoseLines(out / "trajectory.tum");
    EXPECT_TRUE(mid_run) << "the run ended before it could be signalled\n" << child.Describe();
    child.Signal(sig);
    const int status = child.Wait();
    EXPECT_FALSE(child.timed_out()) << child.Describe();
    EXPECT_FALSE(child.killed_by_signal()) << child.Describe();
    log_ = child.Describe();
    return status;
  }
  // What a cleanly stopped run leaves: every output, stats saying how it stopped.
  void ExpectCleanStop(const fs::path& out, const std::string& signal_name, const std::vector<std::string>& seen,
                       bool deterministic) {
    for (const char* f : {"trajectory.tum", "keyframes.tum", "stats.json"})
      EXPECT_TRUE(fs::exists(out / f)) << f << " missing\n" << log_;
    for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
    const nlohmann::json s = ReadStats(out);
    EXPECT_TRUE(s.value("interrupted", false)) << s.dump(2);
    EXPECT_EQ(s.value("stop_reason", ""), "signal");
    EXPECT_EQ(s.value("signal", ""), signal_name);
    const std::vector<std::string> lines = PoseLines(out / "trajectory.tum");
    const Trajectory traj = ReadFiniteTrajectory(out / "trajectory.tum");
    EXPECT_EQ(traj.size(), lines.size());
    // Every pose streamed before the signal is kept, and the run stopped well before the end.
    ASSERT_GE(lines.size(), seen.size());
    for (size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(lines[i], seen[i]) << "pose " << i;
    EXPECT_LT(lines.size() + 10, FrameStamps(dir_ / "seq/mav0").size()) << "stopped near the end";
    EXPECT_EQ(s.value("frames_with_estimate", -1), static_cast<int>(lines.size()));
    ASSERT_TRUE(s.contains("last_frame_t_ns"));
    EXPECT_EQ(s["last_frame_t_ns"].get<long long>(), traj.back().t) << "last frame time";
    if (deterministic) ExpectPrefixOfFullRun(lines);
  }

  fs::path dir_;
  std::vector<std::string> full_;
  double full_wall_s_ = 0;
  std::string log_;
};

TEST_F(InterruptRun, SigintWritesEveryOutputAndExits130) {
  const fs::path out = dir_ / "out";
  std::vector<std::string> seen;
  EXPECT_EQ(StopWithSignal(out, SIGINT, true, &seen), 130) << log_;
  ExpectCleanStop(out, "SIGINT", seen, true);
  EXPECT_NE(log_.find("run stopped (signal, SIGINT)"), std::string::npos) << log_;
}

TEST_F(InterruptRun, SigtermWritesEveryOutputAndExits143) {
  const fs::path out = dir_ / "out";
  std::vector<std::string> seen;
  EXPECT_EQ(StopWithSignal(out, SIGTERM, true, &seen), 143) << log_;
  ExpectCleanStop(out, "SIGTERM", seen, true);
}

TEST_F(InterruptRun, SigintStopsTheThreadedPipelineToo) {
  const fs::path out = dir_ / "out";
  std::vector<std::string> seen;
  EXPECT_EQ(StopWithSignal(out, SIGINT, false, &seen), 130) << log_;
  ExpectCleanStop(out, "SIGINT", seen, false);
  EXPECT_EQ(ReadStats(out)["stop"].value("queued_frames", ""), "finished");
}

TEST_F(InterruptRun, SecondSigintExitsAtOnceWithoutHalfFiles) {
  const fs::path out = dir_ / "out";
  DkvinsChild child(Args(out), out.string() + "_logs");
  ASSERT_TRUE(child.RunningUntil([&] { return PoseLines(out / "trajectory.tum").size() >= 10; })) << child.Describe();
  child.Signal(SIGINT);
  child.Signal(SIGINT);  // impatient user: the second one ends the process wherever it is
  EXPECT_EQ(child.Wait(), 130) << child.Describe();
  EXPECT_FALSE(child.killed_by_signal()) << child.Describe();
  // Whatever was left is whole: the trajectory parses (streamed or final), a final file exists
  // complete or not at all.
  const std::vector<std::string> lines = PoseLines(out / "trajectory.tum");
  EXPECT_EQ(ReadFiniteTrajectory(out / "trajectory.tum").size(), lines.size());
  ExpectPrefixOfFullRun(lines);
  if (fs::exists(out / "keyframes.tum")) ReadFiniteTrajectory(out / "keyframes.tum");
  if (fs::exists(out / "stats.json")) {
    EXPECT_TRUE(ReadStats(out).value("interrupted", false));
  }
}

// SIGKILL `delay_s` after the run had streamed some poses: the streamed file parses and holds
// every pose that was there at least `delay_s` before the kill. Returns the poses left.
std::vector<std::string> KillAfter(const fs::path& out, std::vector<std::string> args, double delay_s) {
  DkvinsChild child(args, out.string() + "_logs");
  EXPECT_TRUE(child.RunningUntil([&] { return PoseLines(out / "trajectory.tum").size() >= 10; }))
      << "the run ended before it could be killed\n" << child.Describe();
  const std::vector<std::string> old = PoseLines(out / "trajectory.tum");
  std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  const bool still_running = child.Running();
  child.Signal(SIGKILL);
  EXPECT_EQ(child.Wait(), 128 + SIGKILL);
  EXPECT_TRUE(still_running) << "the run finished before the kill\n" << child.Describe();
  EXPECT_FALSE(fs::exists(out / "stats.json")) << "a killed run must not look finished";
  const std::vector<std::string> lines = PoseLines(out / "trajectory.tum");
  EXPECT_EQ(ReadFiniteTrajectory(out / "trajectory.tum").size(), lines.size()) << "the streamed file does not parse";
  EXPECT_GE(lines.size(), old.size());
  for (size_t i = 0; i < std::min(old.size(), lines.size()); ++i) EXPECT_EQ(lines[i], old[i]) << "pose " << i << " lost";
  return lines;
}

TEST_F(InterruptRun, SigkillLeavesTheStreamedPoses) {
  const fs::path out = dir_ / "out";
  // Deterministic: the poses left are exactly the first poses of the full run. Killed 20 ms after
  // the 10th pose: the whole 6 s sequence takes ~0.4 s here, so a longer wait (0.2 s) reached the
  // end of the run on a fast build and the kill found a finished one.
  ExpectPrefixOfFullRun(KillAfter(out, Args(out), 0.02));
}

TEST_F(InterruptRun, SigkillLeavesThePosesOlderThanASecond) {
  const fs::path out = dir_ / "out";
  // Real-time playback at 2x paces the 6 s sequence over 3 s, so the run is still going a second
  // after the poses were seen, however fast the machine.
  std::vector<std::string> args = Args(out, /*deterministic=*/false);
  args.insert(args.end(), {"--realtime", "--rate", "2"});
  KillAfter(out, args, 1.1);
}

TEST_F(InterruptRun, MaxSecondsStopsCleanly) {
  const fs::path out = dir_ / "out";
  std::vector<std::string> args = Args(out);
  const size_t full = Full().size();
  const double budget = std::max(0.05, full_wall_s_ / 4);  // a quarter of a full run's wall time
  args.insert(args.end(), {"--max-seconds", std::to_string(budget)});
  const CliResult r = RunDkvins(args, out.string() + "_logs");
  ASSERT_EQ(r.exit_code, 0) << r.Describe();
  const nlohmann::json s = ReadStats(out);
  EXPECT_TRUE(s.value("interrupted", false)) << s.dump(2);
  EXPECT_EQ(s.value("stop_reason", ""), "max_seconds");
  EXPECT_FALSE(s.contains("signal"));
  const std::vector<std::string> lines = PoseLines(out / "trajectory.tum");
  EXPECT_LT(lines.size(), full);
  ExpectPrefixOfFullRun(lines);
  EXPECT_TRUE(fs::exists(out / "keyframes.tum"));
}

TEST_F(InterruptRun, UntilStopsAtThatDataTime) {
  const fs::path out = dir_ / "out";
  std::vector<std::string> args = Args(out);
  args.insert(args.end(), {"--until", "3"});
  const CliResult r = RunDkvins(args, out.string() + "_logs");
  ASSERT_EQ(r.exit_code, 0) << r.Describe();
  const nlohmann::json s = ReadStats(out);
  EXPECT_FALSE(s.value("interrupted", true)) << "--until is a data bound, not an interruption: " << s.dump(2);
  EXPECT_EQ(s.value("stop_reason", ""), "until");
  const std::vector<std::string> lines = PoseLines(out / "trajectory.tum");
  ASSERT_FALSE(lines.empty());
  ExpectPrefixOfFullRun(lines);
  // Exactly the frames within 3 s of the first frame: the full run's next pose is past it.
  const std::vector<long long> frames = FrameStamps(dir_ / "seq/mav0");
  const long long limit = frames.front() + 3'000'000'000LL;
  const Trajectory traj = ReadFiniteTrajectory(out / "trajectory.tum");
  EXPECT_LE(traj.back().t, limit);
  const Trajectory full = ReadFiniteTrajectory(dir_ / "full/trajectory.tum");  // made by ExpectPrefixOfFullRun
  ASSERT_GT(full.size(), traj.size());
  EXPECT_GT(full[traj.size()].t, limit);
  EXPECT_LE(s["last_frame_t_ns"].get<long long>(), limit);
}

TEST(InterruptRunOptions, BadStopOptionsAreErrors) {
  const fs::path dir = test::ScratchDir();
  for (const auto& [opt, value] : std::vector<std::pair<std::string, std::string>>{
           {"--max-seconds", "0"}, {"--until", "-1"}, {"--rate", "2"}}) {
    // Checked before the dataset is opened.
    const CliResult r = RunDkvins({"run", "--dataset", (dir / "none").string(), "--config",
                                   (test::SourceDir() / "configs/euroc/stereo_imu.yaml").string(), "--out",
                                   (dir / "out").string(), opt, value},
                                  dir / "logs");
    EXPECT_EQ(r.exit_code, 2) << r.Describe();
    EXPECT_NE(r.err.find(opt + ": "), std::string::npos) << r.Describe();
  }
}

// Loop closure on real images (the micro EuRoC slice, threaded): an interrupted run finishes the
// keyframe loop closure is on, abandons the rest within the 2 s bound, and still writes
// trajectory_loop.tum. Needs the loop tests' vocabulary (ctest -R loop.fixture).
TEST(InterruptRunLoop, SigintAbandonsTheLoopBacklogQuickly) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const fs::path voc = test::BinaryDir() / "vocab/orb_default.bin";
  if (!fs::exists(voc)) GTEST_SKIP() << voc << " not built (ctest -R loop.fixture)";
  const fs::path dir = test::ScratchDir();
  std::ifstream in(test::SourceDir() / "configs/euroc/stereo_imu.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), {});
  const size_t at = yaml.find("\nloop:\n");
  ASSERT_NE(at, std::string::npos);
  yaml.insert(at + 7, "  vocabulary: " + voc.string() + "\n");
  std::ofstream(dir / "loop.yaml") << yaml;
  const fs::path out = dir / "out";
  DkvinsChild child({"run", "--dataset", (test::SharedDir() / "data/euroc_v101_micro").string(), "--config",
                     (dir / "loop.yaml").string(), "--out", out.string(), "--no-progress"},
                    dir / "logs");
  ASSERT_TRUE(child.RunningUntil([&] { return PoseLines(out / "trajectory.tum").size() >= 30; })) << child.Describe();
  child.Signal(SIGINT);
  EXPECT_EQ(child.Wait(), 130) << child.Describe();
  const nlohmann::json s = ReadStats(out);
  EXPECT_TRUE(s.value("loop_enabled", false)) << s.dump(2);
  EXPECT_EQ(s.value("signal", ""), "SIGINT");
  ASSERT_TRUE(s.contains("stop")) << s.dump(2);
  EXPECT_LE(s["stop"].value("loop_finish_s", 99.0), 2.0) << s.dump(2);
  EXPECT_TRUE(fs::exists(out / "trajectory_loop.tum"));
}

}  // namespace
}  // namespace dkvins::robustness
