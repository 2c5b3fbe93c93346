#include "io/tum_stream_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "io/trajectory_io.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Trajectory Poses(int n) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const SE3 T(so3::ExpQuat(Vec3(0.1 * i, -0.02 * i, 0.3)), Vec3(1.0 / 3 + i, -2.5e-7 * i, 1e6 + i));
    t.push_back({1403636580838560000LL + 50'000'000LL * i, T});
  }
  return t;
}

TEST(TumStreamWriter, WritesTheSameBytesAsTheAtomicWriter) {
  const fs::path dir = test::ScratchDir();
  const Trajectory traj = Poses(25);
  WriteTumTrajectory((dir / "atomic.tum").string(), traj);
  TumStreamWriter w((dir / "stream.tum").string());
  for (const auto& p : traj) w.Add(p);
  w.Close();
  EXPECT_EQ(Slurp(dir / "stream.tum"), Slurp(dir / "atomic.tum"));
  w.Close();  // idempotent
}

TEST(TumStreamWriter, EveryAddedPoseIsReadableBeforeClose) {
  const fs::path dir = test::ScratchDir();
  const Trajectory traj = Poses(5);
  TumStreamWriter w((dir / "t.tum").string(), /*sync_period_s=*/3600);
  for (size_t i = 0; i < traj.size(); ++i) {
    w.Add(traj[i]);
    // Another reader (a process after this one was killed) sees whole lines, all of them.
    const Trajectory read = ReadTumTrajectory((dir / "t.tum").string());
    ASSERT_EQ(read.size(), i + 1);
    EXPECT_EQ(read.back().t, traj[i].t);
    EXPECT_EQ(Slurp(dir / "t.tum").back(), '\n');
  }
}

TEST(TumStreamWriter, SyncsInTheBackgroundWithoutStallingTheWriter) {
  const fs::path dir = test::ScratchDir();
  TumStreamWriter w((dir / "t.tum").string(), /*sync_period_s=*/0.01);
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& p : Poses(50)) {
    w.Add(p);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  w.Close();
  EXPECT_EQ(ReadTumTrajectory((dir / "t.tum").string()).size(), 50u);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

// Threads of this process, from /proc/self/status.
int ThreadCount() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
  return -1;
}

TEST(TumStreamWriter, InlineSyncStartsNoThreadAndSyncsFromAdd) {
  const fs::path dir = test::ScratchDir();
  const int before = ThreadCount();
  ASSERT_GT(before, 0);
  TumStreamWriter w((dir / "t.tum").string(), /*sync_period_s=*/0.0, TumStreamWriter::SyncMode::kInline);
  EXPECT_EQ(ThreadCount(), before);
  for (const auto& p : Poses(5)) w.Add(p);
  EXPECT_EQ(w.syncs(), 5);  // period 0: every Add syncs
  w.Close();
  EXPECT_EQ(ReadTumTrajectory((dir / "t.tum").string()).size(), 5u);
}

TEST(TumStreamWriter, InlineSyncWaitsForThePeriod) {
  const fs::path dir = test::ScratchDir();
  TumStreamWriter w((dir / "t.tum").string(), /*sync_period_s=*/3600.0, TumStreamWriter::SyncMode::kInline);
  for (const auto& p : Poses(5)) w.Add(p);
  EXPECT_EQ(w.syncs(), 0);
  w.Close();
  EXPECT_EQ(ReadTumTrajectory((dir / "t.tum").string()).size(), 5u);
}

TEST(TumStreamWriter, FullDiskRemovesTheFileAndNamesIt) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const fs::path dir = test::ScratchDir();
  const fs::path p = dir / "t.tum";
  fs::create_symlink("/dev/full", p);  // every write fails with ENOSPC
  try {
    TumStreamWriter w(p.string());
    w.Add(Poses(1)[0]);
    FAIL() << "no error on a full disk";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ": write failed"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(p))) << "a half-written stream must not stay under its name";
}

TEST(TumStreamWriter, UnwritableFolderIsAnError) {
  EXPECT_THROW(TumStreamWriter("/nonexistent_dkvins_dir/t.tum"), DataError);
}

}  // namespace
}  // namespace dkvins::io
