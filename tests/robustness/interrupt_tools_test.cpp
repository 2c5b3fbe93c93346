// Issue 23: `dkvins sim` and `dkvins vocab build` stopped by a signal never leave output that
// looks complete: the sim's partial sequence is removed (SIGKILL leaves only OUT/sim.partial),
// vocab build writes no vocabulary; both say so and exit 130 (SIGINT) / 143 (SIGTERM).
#include <gtest/gtest.h>

#include "child_process.h"
#include "fault_injection.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

bool HasPng(const fs::path& dir) {
  std::error_code ec;
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
    if (it->path().extension() == ".png") return true;
  return false;
}

// A long rendered simulation, stopped once its first images are on disk.
int InterruptSim(const fs::path& out, int sig, std::string* log) {
  DkvinsChild child({"sim", "--out", out.string(), "--duration", "60", "--threads", "2", "--quiet"},
                    out.string() + "_logs");
  EXPECT_TRUE(child.RunningUntil([&] { return HasPng(out / "sim.partial/mav0/cam0/data"); }))
      << "the simulation ended before it could be signalled\n" << child.Describe();
  child.Signal(sig);
  const int status = child.Wait();
  *log = child.Describe();
  EXPECT_FALSE(child.timed_out()) << *log;
  return status;
}

TEST(InterruptSim, SigintRemovesThePartialSequence) {
  const fs::path out = test::ScratchDir() / "seq";
  std::string log;
  EXPECT_EQ(InterruptSim(out, SIGINT, &log), 130) << log;
  EXPECT_FALSE(fs::exists(out / "mav0")) << log;
  EXPECT_FALSE(fs::exists(out / "sim.partial")) << log;
  EXPECT_NE(log.find("dkvins sim: interrupted by SIGINT"), std::string::npos) << log;
}

TEST(InterruptSim, SigtermRemovesThePartialSequence) {
  const fs::path out = test::ScratchDir() / "seq";
  std::string log;
  EXPECT_EQ(InterruptSim(out, SIGTERM, &log), 143) << log;
  EXPECT_FALSE(fs::exists(out / "mav0")) << log;
  EXPECT_FALSE(fs::exists(out / "sim.partial")) << log;
}

TEST(InterruptSim, SigkillNeverLeavesACompleteLookingSequence) {
  const fs::path out = test::ScratchDir() / "seq";
  std::string log;
  EXPECT_EQ(InterruptSim(out, SIGKILL, &log), 128 + SIGKILL) << log;
  EXPECT_FALSE(fs::exists(out / "mav0")) << "only the staging folder may be left\n" << log;
  EXPECT_TRUE(fs::exists(out / "sim.partial/mav0")) << log;
  // A later simulation into the same folder cleans it up.
  const CliResult r = RunDkvins({"sim", "--out", out.string(), "--features-only", "--duration", "3", "--quiet"},
                                out.string() + "_logs2");
  ASSERT_EQ(r.exit_code, 0) << r.Describe();
  EXPECT_TRUE(fs::exists(out / "mav0/features0/data.csv"));
  EXPECT_FALSE(fs::exists(out / "sim.partial"));
}

TEST(InterruptVocab, SigintWritesNoVocabulary) {
  const fs::path dir = test::ScratchDir();
  // Images to describe: the real micro EuRoC slice, or a short rendered simulation without it.
  std::string seq = (test::SharedDir() / "data/euroc_v101_micro").string();
  if (test::SharedDir().empty() || !fs::exists(seq)) {
    seq = (dir / "seq").string();
    const CliResult sim = RunDkvins({"sim", "--out", seq, "--duration", "3", "--threads", "2", "--quiet"}, dir / "sim_logs");
    ASSERT_EQ(sim.exit_code, 0) << sim.Describe();
  }
  const fs::path voc = dir / "voc.bin";
  DkvinsChild child({"vocab", "build", "--dataset", seq, seq, seq, seq, "--both-cameras", "--k", "4", "--levels", "2",
                     "--out", voc.string()},
                    dir / "logs");
  ASSERT_TRUE(child.WaitForHandler(SIGINT)) << child.Describe();
  child.Signal(SIGINT);
  EXPECT_EQ(child.Wait(), 130) << child.Describe();
  EXPECT_FALSE(fs::exists(voc)) << child.Describe();
  EXPECT_FALSE(fs::exists(voc.string() + ".tmp"));
  EXPECT_NE(child.Describe().find("dkvins vocab build: interrupted by SIGINT; no vocabulary written"), std::string::npos)
      << child.Describe();
}

}  // namespace
}  // namespace dkvins::robustness
