// Damaged ROS bags through the real CLI (`dkvins run`, `dkvins bag info`): a bag written by
// python3-rosbag from a simulated sequence, then truncated, given wrong sizes or op codes, or a
// corrupt chunk. Structural damage stops at once with one `dkvins: error:` line naming the file
// and offset (exit 2); a corrupt chunk costs only its messages, the run goes on.
#include <gtest/gtest.h>

#include <fstream>

#include "fault_injection.h"
#include "io/rosbag/bag_reader.h"
#include "sim/euroc_writer.h"
#include "support/bag_writer.h"
#include "support/shared_product.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

std::vector<uint8_t> ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteAll(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

class BagFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One sequence for the suite, made by the first of the test processes (ctest runs each alone).
    dir_ = new fs::path(test::SharedProduct("BagFaults", "data", [](const fs::path& dir) {
      sim::SimOptions so;
      so.trajectory = sim::TrajectoryKind::kEasy;
      so.duration_s = 3.0;
      so.seed = 3;
      so.progress = false;
      sim::WriteEurocSequence(so, (dir / "seq").string());
    }));
  }
  static void TearDownTestSuite() { delete dir_; }
  void SetUp() override {
    if (!fs::exists(Clean())) DKVINS_WRITE_BAG_OR_SKIP(*dir_ / "seq", Clean(), "bz2", "mono8", "--chunk-kib 1024");
    bytes_ = ReadAll(Clean());
    chunks_ = io::BagReader::Open(Clean().string())->chunks();
    ASSERT_GE(chunks_.size(), 6u);
  }
  static fs::path Clean() { return *dir_ / "clean.bag"; }
  fs::path Write(const std::string& name, const std::vector<uint8_t>& b) const {
    const fs::path p = *dir_ / (name + ".bag");
    WriteAll(p, b);
    return p;
  }
  CliResult Run(const fs::path& bag, const std::string& name) const {
    return RunPipeline(bag, *dir_ / ("out_" + name), "configs/euroc/stereo_imu.yaml");
  }
  // Exit 2, not a crash, one error line containing `what`.
  static void ExpectCleanError(const CliResult& r, const std::string& what) {
    EXPECT_FALSE(r.crashed) << r.Describe();
    EXPECT_EQ(r.exit_code, 2) << r.Describe();
    EXPECT_NE(r.err.find("dkvins: error: "), std::string::npos) << r.Describe();
    EXPECT_NE(r.err.find(what), std::string::npos) << r.Describe();
  }

  static fs::path* dir_;
  std::vector<uint8_t> bytes_;
  std::vector<io::BagChunkInfo> chunks_;
};
fs::path* BagFaults::dir_ = nullptr;

TEST_F(BagFaults, TruncatedBagStopsWithOneErrorLine) {
  const fs::path p = Write("truncated", std::vector<uint8_t>(bytes_.begin(), bytes_.begin() + static_cast<long>(chunks_[3].data_offset + 100)));
  ExpectCleanError(Run(p, "truncated"), "lies outside the file");
  ExpectCleanError(RunDkvins({"bag", "info", p.string()}, *dir_ / "info_truncated"), "the bag is truncated");
}

TEST_F(BagFaults, WrongChunkLengthStopsNamingTheChunk) {
  std::vector<uint8_t> b = bytes_;
  uint32_t len = 0;
  std::memcpy(&len, &b[chunks_[2].data_offset - 4], 4);
  len += 4096;
  std::memcpy(&b[chunks_[2].data_offset - 4], &len, 4);
  ExpectCleanError(Run(Write("wrong_size", b), "wrong_size"), "chunk 2 at offset " + std::to_string(chunks_[2].position));
}

TEST_F(BagFaults, BadOpCodeStopsNamingTheRecord) {
  std::vector<uint8_t> b = bytes_;
  const std::string op = "op=";
  auto it = std::search(b.begin() + static_cast<long>(chunks_[1].position), b.end(), op.begin(), op.end());
  it[3] = 0x42;
  ExpectCleanError(Run(Write("bad_op", b), "bad_op"), "expected a chunk record (op 0x05), found op 0x42");
}

TEST_F(BagFaults, NotABagStopsWithOneErrorLine) {
  const fs::path p = *dir_ / "text.bag";
  std::ofstream(p) << "this is not a bag\n";
  ExpectCleanError(Run(p, "text"), "not a ROS bag");
}

TEST_F(BagFaults, CorruptChunkInTheMiddleSkipsOnlyItsMessages) {
  std::vector<uint8_t> b = bytes_;
  const io::BagChunkInfo& bad = chunks_[chunks_.size() / 2];
  for (uint64_t i = 32; i < 96; ++i) b[bad.data_offset + i] ^= 0xa5;
  const CliResult r = Run(Write("corrupt_chunk", b), "corrupt_chunk");
  EXPECT_FALSE(r.crashed) << r.Describe();
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  EXPECT_NE(r.err.find("chunk " + std::to_string(chunks_.size() / 2) + " at offset " + std::to_string(bad.position) +
                       " (bz2): bz2 data are corrupt"),
            std::string::npos)
      << r.Describe();
  EXPECT_NE(r.err.find("its messages are skipped"), std::string::npos);
  const Trajectory est = ReadFiniteTrajectory(*dir_ / "out_corrupt_chunk/trajectory.tum");
  const auto frames = FrameStamps(*dir_ / "seq/mav0");
  EXPECT_GT(est.size(), frames.size() / 2);
  EXPECT_LT(est.size(), frames.size());
  EXPECT_GT(est.back().t, bad.end_time);  // the run went on past the damage
}

TEST_F(BagFaults, GroundTruthIsCheckedAgainstTheBagBeforeTheRun) {
  const fs::path gt = *dir_ / "seq/mav0/state_groundtruth_estimate0/data.csv";
  CliResult r = RunDkvins({"run", "--dataset", Clean().string(), "--config",
                           (test::SourceDir() / "configs/euroc/stereo_imu.yaml").string(), "--out",
                           (*dir_ / "out_gt").string(), "--gt", gt.string(), "--deterministic", "--no-progress",
                           "--overwrite"},  // the suite's folder outlives a run of the same binary
                          *dir_ / "out_gt_logs");
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  EXPECT_NE(r.out.find("ATE (SE3-aligned"), std::string::npos) << r.Describe();
  // The same poses 1000 s later: another sequence's ground truth, refused before the first frame.
  std::vector<std::string> lines = ReadLines(gt);
  for (auto& l : lines)
    if (!l.empty() && l[0] != '#') l = WithStamp(l, std::stoll(l.substr(0, l.find(','))) + 1'000'000'000'000LL);
  WriteLines(*dir_ / "other_gt.csv", lines);
  r = RunDkvins({"run", "--dataset", Clean().string(), "--config",
                 (test::SourceDir() / "configs/euroc/stereo_imu.yaml").string(), "--out", (*dir_ / "out_other_gt").string(),
                 "--gt", (*dir_ / "other_gt.csv").string(), "--no-progress"},
                *dir_ / "out_other_gt_logs");
  ExpectCleanError(r, "do not overlap the dataset's frames");
  EXPECT_FALSE(fs::exists(*dir_ / "out_other_gt/trajectory.tum"));
}

}  // namespace
}  // namespace dkvins::robustness
