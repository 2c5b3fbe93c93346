// The one definition of median, percentile (nearest rank) and atomic file writes.
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sample_stats.h"

namespace dkvins {
namespace {
namespace fs = std::filesystem;

TEST(SampleStats, MedianIsTheMiddleOrTheMeanOfTheTwoMiddleValues) {
  EXPECT_EQ(Median({3, 1, 2}), 2.0);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_TRUE(std::isnan(Median({})));
}

TEST(SampleStats, PercentileIsTheNearestRank) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // 1..100, unsorted
  EXPECT_EQ(Percentile(v, 0.99), 99.0);
  EXPECT_EQ(Percentile(v, 0.5), 50.0);
  EXPECT_EQ(Percentile(v, 1.0), 100.0);
  EXPECT_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_EQ(Percentile({5, 1, 9, 3, 7, 2, 8, 4, 6, 10}, 0.99), 10.0);  // ceil(9.9) = 10th of 10
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
}

TEST(SampleStats, PeakRssIsPositive) { EXPECT_GT(PeakRssMiB(), 1.0); }

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path Scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dkvins_atomic_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(AtomicFile, WritesTheBytesAndLeavesNoTemporaryFile) {
  const fs::path d = Scratch("ok");
  const std::string bytes("a\0b\nc", 5);
  WriteFileAtomically((d / "f.bin").string(), bytes);
  EXPECT_EQ(Read(d / "f.bin"), bytes);
  EXPECT_FALSE(fs::exists(d / "f.bin.tmp"));
  WriteFileAtomically((d / "f.bin").string(), [](std::ostream& o) { o << "second"; });
  EXPECT_EQ(Read(d / "f.bin"), "second");
  fs::remove_all(d);
}

TEST(AtomicFile, MissingFolderIsADataErrorNamingThePath) {
  const fs::path p = Scratch("nodir") / "no/such/folder/f.txt";
  try {
    WriteFileAtomically(p.string(), "x");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ": cannot write: "), std::string::npos) << e.what();
  }
}

TEST(AtomicFile, AFolderInTheWayKeepsItAndRemovesTheTemporaryFile) {
  const fs::path d = Scratch("inway");
  fs::create_directories(d / "f.txt/child");  // a non-empty folder under the final name: rename fails
  try {
    WriteFileAtomically((d / "f.txt").string(), "x");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("into place"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(d / "f.txt/child"));
  EXPECT_FALSE(fs::exists(d / "f.txt.tmp"));
  fs::remove_all(d);
}

}  // namespace
}  // namespace dkvins
