// Case 9 of issue 7: the output folder cannot be created or written, and the disk fills up while
// writing. `dkvins run` must exit 2 naming the file, and never leave a partial file under a
// final name (the writers go through NAME.tmp + rename).
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <unistd.h>

#include <fstream>

#include "fault_injection.h"
#include "io/trajectory_io.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

class OutputFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::ScratchDir();
    sim::SimOptions o = DefaultSimOptions();
    o.duration_s = 4;
    o.num_landmarks = 300;
    WriteSimSequence(o, dir_ / "seq");
  }
  CliResult Run(const fs::path& out) { return RunPipeline(dir_ / "seq", out); }
  // Every file in `out` with a final name is complete: the trajectories parse to as many poses
  // as they have lines and end with a newline; no NAME.tmp is left behind.
  static void ExpectNoPartialFiles(const fs::path& out) {
    if (!fs::exists(out)) return;
    for (const auto& e : fs::directory_iterator(out)) {
      EXPECT_NE(e.path().extension(), ".tmp") << "temporary file left: " << e.path();
      if (e.path().extension() == ".tum") {
        std::ifstream in(e.path(), std::ios::binary);
        const std::string text(std::istreambuf_iterator<char>(in), {});
        EXPECT_TRUE(!text.empty() && text.back() == '\n') << e.path() << " does not end with a newline";
        ReadFiniteTrajectory(e.path());
      }
    }
  }
  fs::path dir_;
};

TEST_F(OutputFaults, MissingOutputFolderIsCreated) {
  const CliResult r = Run(dir_ / "a/b/c");
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  EXPECT_FALSE(ReadFiniteTrajectory(dir_ / "a/b/c/trajectory.tum").empty());
}

TEST_F(OutputFaults, OutputPathIsAFile) {
  std::ofstream(dir_ / "file") << "x";
  for (const fs::path& out : {dir_ / "file", dir_ / "file/sub"}) {
    const CliResult r = RunPipeline(dir_ / "seq", out, "configs/euroc/stereo_imu.yaml", dir_ / "logs");
    EXPECT_FALSE(r.crashed) << r.Describe();
    EXPECT_EQ(r.exit_code, 2) << r.Describe();
    EXPECT_NE(r.err.find("dkvins: error: " + out.string() + ": cannot create output directory"), std::string::npos)
        << r.Describe();
  }
}

TEST_F(OutputFaults, ReadOnlyOutputFolder) {
  if (geteuid() == 0) GTEST_SKIP() << "running as root: permissions do not stop writes (see the /dev/full cases)";
  fs::create_directories(dir_ / "ro");
  fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  const CliResult r = Run(dir_ / "ro");
  fs::permissions(dir_ / "ro", fs::perms::owner_all);
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_NE(r.err.find("trajectory.tum: cannot write"), std::string::npos) << r.Describe();
  EXPECT_FALSE(fs::exists(dir_ / "ro/trajectory.tum"));
}

// A write that fails like a full disk: the temporary file is a link to /dev/full (ENOSPC).
TEST_F(OutputFaults, DiskFullKeepsThePreviousCompleteFile) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const fs::path out = dir_ / "out";
  const CliResult first = Run(out);
  ASSERT_EQ(first.exit_code, 0) << first.Describe();
  const Trajectory before = ReadFiniteTrajectory(out / "trajectory.tum");
  fs::create_symlink("/dev/full", out / "trajectory.tum.tmp");
  const CliResult r = Run(out);
  EXPECT_FALSE(r.crashed) << r.Describe();
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_NE(r.err.find("dkvins: error: " + (out / "trajectory.tum").string() + ": write failed"), std::string::npos)
      << r.Describe();
  EXPECT_EQ(ReadFiniteTrajectory(out / "trajectory.tum").size(), before.size()) << "the old complete file must stay";
  ExpectNoPartialFiles(out);
}

TEST_F(OutputFaults, DiskFullOnLaterFileLeavesNoPartial) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  fs::create_symlink("/dev/full", out / "keyframes.tum.tmp");
  const CliResult r = Run(out);
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_NE(r.err.find((out / "keyframes.tum").string() + ": write failed"), std::string::npos) << r.Describe();
  EXPECT_FALSE(fs::exists(out / "keyframes.tum"));
  EXPECT_FALSE(fs::exists(out / "stats.json"));
  ExpectNoPartialFiles(out);  // trajectory.tum was written before, completely
}

// A real full disk: a 4 KiB tmpfs (needs CAP_SYS_ADMIN; skipped otherwise).
TEST_F(OutputFaults, TinyTmpfs) {
  const fs::path out = dir_ / "tiny";
  fs::create_directories(out);
  if (mount("tmpfs", out.c_str(), "tmpfs", 0, "size=4k") != 0) GTEST_SKIP() << "cannot mount a tmpfs here";
  const CliResult r = Run(out);
  ExpectNoPartialFiles(out);
  const bool traj = fs::exists(out / "trajectory.tum");
  umount(out.c_str());
  EXPECT_FALSE(r.crashed) << r.Describe();
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_NE(r.err.find("write failed"), std::string::npos) << r.Describe();
  EXPECT_FALSE(traj) << "trajectory.tum (> 4 KiB) cannot be complete on a 4 KiB disk";
}

}  // namespace
}  // namespace dkvins::robustness
