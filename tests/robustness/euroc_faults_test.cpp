// Cases 1, 2, 4, 5 and 8 of issue 7 on a damaged copy of the real EuRoC slice
// (../shared/data/euroc_v101_micro: 95 stereo frames of V1_01, 20 Hz, full IMU), run through
// `dkvins run`: dropped and unpaired frames, IMU damage, broken/blank/saturated images.
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "fault_injection.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

class EurocFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    if (test::SharedDir().empty() || !fs::exists(test::SharedDir() / "data/euroc_v101_micro")) GTEST_SKIP() << "no ../shared/data/euroc_v101_micro";
    dir_ = test::ScratchDir();
    CopyMicroEuroc(dir_ / "seq");
    mav0_ = dir_ / "seq/mav0";
    frames_ = FrameStamps(mav0_);
    gt_ = GroundTruth(mav0_);
  }
  fs::path Png(int cam, size_t frame) const {
    return mav0_ / ("cam" + std::to_string(cam)) / "data" / (std::to_string(frames_[frame]) + ".png");
  }
  Trajectory RunOk() {
    result_ = RunPipeline(dir_ / "seq", dir_ / "out");
    EXPECT_FALSE(result_.crashed) << result_.Describe();
    EXPECT_EQ(result_.exit_code, 0) << result_.Describe();
    if (!fs::exists(dir_ / "out/trajectory.tum")) {
      ADD_FAILURE() << "no trajectory\n" << result_.Describe();
      return {};
    }
    return ReadFiniteTrajectory(dir_ / "out/trajectory.tum");
  }
  // An ATE bound near the measured value (deterministic run): twice it plus 1 mm. The slice is
  // nearly static (ground-truth positions spread 0.8 mm rms), so these bounds catch drift and
  // jumps after the damage, not a frozen estimate (pipeline/vio_real_data_test.cpp checks motion).
  static double Bound(double measured_m) { return 2.0 * measured_m + 0.001; }
  // Frames [a, b) (indices): coverage and ATE against the ground truth.
  void ExpectGood(const Trajectory& est, size_t a, size_t b, double min_coverage, double max_ate) {
    const long long t0 = frames_[a], t1 = b < frames_.size() ? frames_[b] : frames_.back() + 1;
    const double cov = Coverage(est, frames_, t0, t1), ate = AteRmse(est, gt_, t0, t1);
    std::cout << "  frames [" << a << ", " << b << "): coverage " << cov << ", ATE " << ate << " m\n";
    EXPECT_GE(cov, min_coverage);
    EXPECT_LT(ate, max_ate);
  }
  bool LogHas(const std::string& s) const {
    return result_.err.find(s) != std::string::npos || result_.out.find(s) != std::string::npos;
  }

  fs::path dir_, mav0_;
  std::vector<long long> frames_;
  Trajectory gt_;
  CliResult result_;
};

TEST_F(EurocFaults, Clean) {
  const Trajectory est = RunOk();
  ExpectGood(est, 1, frames_.size(), 0.98, Bound(1.02e-3));
}

// Case 1: a dropped frame, a 1 s burst of dropped frames in both cameras, and 5 right images
// fewer than left ones (unequal counts: those frames run as mono).
TEST_F(EurocFaults, DroppedFramesAndUnequalStereoCounts) {
  const long long single = frames_[20];
  EditCsv(mav0_ / "cam0/data.csv", [&](std::string&, long long t) { return t != single; });
  for (int c : {0, 1})
    EditCsv(mav0_ / ("cam" + std::to_string(c)) / "data.csv",
            [&](std::string&, long long t) { return t < frames_[40] || t >= frames_[60]; });
  EditCsv(mav0_ / "cam1/data.csv", [&](std::string&, long long t) { return t < frames_[70] || t >= frames_[75]; });
  const Trajectory est = RunOk();
  EXPECT_TRUE(LogHas("cam1/data.csv: warning: no cam1 image within 1000000 ns of cam0 frame " +
                     std::to_string(frames_[70]) + "; frame kept as mono"))
      << result_.Describe();
  EXPECT_TRUE(LogHas("cam1 image at " + std::to_string(single) + " has no cam0 partner; ignored")) << result_.Describe();
  EXPECT_EQ(Coverage(est, frames_, frames_[40], frames_[60]), 0.0);
  ExpectGood(est, 1, 40, 0.95, Bound(0.82e-3));
  ExpectGood(est, 60, frames_.size(), 0.95, Bound(0.90e-3));
}

// Cases 2 and 4: a 0.5 s IMU gap, swapped and duplicated rows, NaN / Inf / 1e6 m/s^2 rows.
TEST_F(EurocFaults, ImuDamage) {
  const fs::path imu = mav0_ / "imu0/data.csv";
  auto lines = ReadLines(imu);
  auto line_of = [&](long long t) {
    for (size_t i = 0; i < lines.size(); ++i)
      if (!lines[i].empty() && lines[i][0] != '#' && std::atoll(lines[i].c_str()) >= t) return i;
    return lines.size();
  };
  const size_t nan_row = line_of(frames_[10]), inf_row = line_of(frames_[12]), big_row = line_of(frames_[14]);
  lines[nan_row] = WithField(lines[nan_row], 2, "NaN");
  lines[inf_row] = WithField(lines[inf_row], 4, "inf");
  lines[big_row] = WithField(lines[big_row], 5, "1000000");
  const size_t swap_row = line_of(frames_[30]);
  std::swap(lines[swap_row], lines[swap_row + 1]);
  const size_t dup_row = line_of(frames_[35]);
  lines.insert(lines.begin() + static_cast<long>(dup_row), lines[dup_row]);
  const size_t gap0 = line_of(frames_[50]), gap1 = line_of(frames_[60]);  // 0.5 s without IMU
  lines.erase(lines.begin() + static_cast<long>(gap0), lines.begin() + static_cast<long>(gap1));
  WriteLines(imu, lines);
  const Trajectory est = RunOk();
  const std::string f = "imu0/data.csv:";
  EXPECT_TRUE(LogHas(f + std::to_string(nan_row + 1) + ": warning: column 3 is not finite ('NaN')")) << result_.Describe();
  EXPECT_TRUE(LogHas(f + std::to_string(inf_row + 1) + ": warning: column 5 is not finite ('inf')")) << result_.Describe();
  EXPECT_TRUE(LogHas(f + std::to_string(big_row + 1) + ": warning: |accel| component 1e+06 m/s^2 exceeds 1000"))
      << result_.Describe();
  EXPECT_TRUE(LogHas(f + std::to_string(swap_row + 2) + ": warning: timestamp")) << result_.Describe();
  EXPECT_TRUE(LogHas(f + std::to_string(dup_row + 2) + ": warning: timestamp")) << result_.Describe();
  EXPECT_TRUE(LogHas("duplicates previous")) << result_.Describe();
  EXPECT_TRUE(LogHas(f + std::to_string(gap0 + 1) + ": warning: IMU gap of 50")) << result_.Describe();
  ExpectGood(est, 1, 50, 0.95, Bound(0.84e-3));
  ExpectGood(est, 60, frames_.size(), 0.9, Bound(3.13e-3));
}

// Case 5: truncated, garbage, empty and wrong-size PNGs are skipped with a warning naming the
// file (a frame whose right image alone is broken runs as mono); all-black and saturated frames are tracked (no features) without harm.
TEST_F(EurocFaults, BrokenBlackAndSaturatedImages) {
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string full = bytes(Png(0, 20));
  std::ofstream(Png(0, 20), std::ios::binary | std::ios::trunc) << full.substr(0, full.size() / 2);  // truncated
  std::string junk = bytes(Png(1, 30));
  for (size_t i = 100; i < junk.size(); i += 7) junk[i] = static_cast<char>(junk[i] ^ 0x5a);         // corrupt
  std::ofstream(Png(1, 30), std::ios::binary | std::ios::trunc) << junk;
  std::ofstream(Png(0, 40), std::ios::trunc).close();                                                 // empty
  cv::imwrite(Png(0, 50).string(), cv::Mat(240, 376, CV_8UC1, cv::Scalar(90)));                       // wrong size
  for (size_t k = 60; k < 62; ++k)
    for (int c : {0, 1}) cv::imwrite(Png(c, k).string(), cv::Mat(480, 752, CV_8UC1, cv::Scalar(0)));   // black
  for (size_t k = 62; k < 64; ++k)
    for (int c : {0, 1}) cv::imwrite(Png(c, k).string(), cv::Mat(480, 752, CV_8UC1, cv::Scalar(255))); // saturated
  const Trajectory est = RunOk();
  for (const auto& [cam, k] : std::vector<std::pair<int, size_t>>{{0, 20}, {1, 30}, {0, 40}})
    EXPECT_TRUE(LogHas(Png(cam, k).string() + ": warning: cannot read image")) << Png(cam, k) << "\n" << result_.Describe();
  EXPECT_TRUE(LogHas(Png(0, 50).string() + ": warning: image is 376x240, calibration says 752x480")) << result_.Describe();
  for (size_t k : {20, 40, 50})
    EXPECT_TRUE(LogHas("frame " + std::to_string(frames_[k]) + ": image unreadable, frame skipped")) << result_.Describe();
  // A broken right image only: the frame is kept as mono.
  EXPECT_TRUE(LogHas("frame " + std::to_string(frames_[30]) + ": right image unreadable, frame used as mono"))
      << result_.Describe();
  EXPECT_EQ(Coverage(est, {frames_[30]}, frames_[30], frames_[30] + 1), 1.0);
  ExpectGood(est, 1, 60, 0.9, Bound(0.82e-3));
  ExpectGood(est, 64, frames_.size(), 0.8, Bound(0.98e-3));
}

// Case 8 on real images: 1 s of textureless (flat grey) frames, then the real images again.
TEST_F(EurocFaults, TexturelessSecondThenRecovery) {
  for (size_t k = 40; k < 60; ++k)
    for (int c : {0, 1}) cv::imwrite(Png(c, k).string(), cv::Mat(480, 752, CV_8UC1, cv::Scalar(128)));
  const Trajectory est = RunOk();
  ExpectGood(est, 1, 40, 0.95, Bound(0.82e-3));
  // Estimates again for the last second (after the loss) and no NaN (checked by RunOk).
  const double cov = Coverage(est, frames_, frames_[75], frames_.back() + 1);
  std::cout << "  coverage of the last second after the loss: " << cov << "\n";
  EXPECT_GE(cov, 0.8);
}

}  // namespace
}  // namespace dkvins::robustness
