// Trajectory arguments (--est, --gt): a folder, a missing file and a file with no poses are named
// as such, not as a read error at line 0.
#include "eval/trajectory_input.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_paths.h"

namespace dkvins::eval {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const std::string& path, const std::string& what) {
  try {
    ReadTrajectoryInput(path, what);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(TrajectoryInput, NamesFoldersMissingFilesAndNonTrajectories) {
  const fs::path dir = test::ScratchDir();
  fs::create_directories(dir / "run");
  std::ofstream(dir / "run/trajectory.tum") << "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n";
  EXPECT_EQ(ErrorOf((dir / "run").string(), "--est"),
            "--est " + (dir / "run").string() + ": is a folder, expected a trajectory file (TUM or EuRoC csv), e.g. " +
                (dir / "run/trajectory.tum").string());
  EXPECT_EQ(ErrorOf((dir / "nope.tum").string(), "--gt"), "--gt " + (dir / "nope.tum").string() + ": not found");
  std::ofstream(dir / "empty.tum") << "# only a comment\n";
  EXPECT_EQ(ErrorOf((dir / "empty.tum").string(), "--est"),
            "--est " + (dir / "empty.tum").string() + ": no valid pose in file (not a TUM or EuRoC csv trajectory?)");
  std::ofstream(dir / "words.txt") << "hello world\n";
  EXPECT_EQ(ErrorOf((dir / "words.txt").string(), "--est"),
            "--est " + (dir / "words.txt").string() + ": no valid pose in file (not a TUM or EuRoC csv trajectory?)");
  EXPECT_EQ(ReadTrajectoryInput((dir / "run/trajectory.tum").string(), "--est").size(), 2u);
}

}  // namespace
}  // namespace dkvins::eval
