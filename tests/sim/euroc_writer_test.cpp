#include "sim/euroc_writer.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/config.h"
#include "core/error.h"
#include "support/test_paths.h"

namespace dkvins::sim {
namespace {
namespace fs = std::filesystem;

SimOptions Short(std::uint32_t seed, int threads) {
  SimOptions o;
  o.duration_s = 0.6;
  o.static_s = 0.2;
  o.blend_s = 0.2;
  o.seed = seed;
  o.threads = threads;
  o.progress = false;
  return o;
}

// FNV-1a over relative path names and contents of every file under dir.
std::map<std::string, std::uint64_t> HashTree(const fs::path& dir) {
  std::map<std::string, std::uint64_t> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream f(e.path(), std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : ss.str()) h = (h ^ c) * 1099511628211ull;
    out[fs::relative(e.path(), dir).string()] = h;
  }
  return out;
}

int CountLines(const fs::path& p) {
  std::ifstream f(p);
  std::string line;
  int n = 0;
  while (std::getline(f, line)) ++n;
  return n;
}

TEST(EurocWriter, SameSeedSameBytesWhateverTheThreads) {
  const fs::path dir = test::ScratchDir();
  const WriteSummary a = WriteEurocSequence(Short(7, 1), (dir / "a").string());
  WriteEurocSequence(Short(7, 2), (dir / "b").string());
  WriteEurocSequence(Short(8, 2), (dir / "c").string());
  EXPECT_EQ(a.num_frames, 13);
  const auto ha = HashTree(dir / "a"), hb = HashTree(dir / "b"), hc = HashTree(dir / "c");
  EXPECT_EQ(ha.size(), 2u * 13u + 9u);  // 26 PNGs, 4 data.csv, 4 sensor.yaml, body.yaml
  EXPECT_EQ(ha, hb);
  EXPECT_NE(ha.at("mav0/cam0/data/1000000000000000000.png"), hc.at("mav0/cam0/data/1000000000000000000.png"));
  EXPECT_NE(ha.at("mav0/imu0/data.csv"), hc.at("mav0/imu0/data.csv"));
}

TEST(EurocWriter, WritesTheEurocLayout) {
  const fs::path dir = test::ScratchDir();
  SimOptions o = Short(3, 2);
  o.blur_exposure_ms = 10.0;
  o.blur_samples = 2;
  o.exposure_changes = true;
  WriteEurocSequence(o, dir.string());
  const fs::path mav = dir / "mav0";
  for (const char* f : {"body.yaml", "cam0/sensor.yaml", "cam1/sensor.yaml", "imu0/sensor.yaml",
                        "state_groundtruth_estimate0/sensor.yaml"}) {
    ASSERT_TRUE(fs::exists(mav / f)) << f;
    std::ifstream in(mav / f);
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first, "%YAML:1.0") << f;
  }
  EXPECT_EQ(CountLines(mav / "cam0/data.csv"), 1 + 13);
  EXPECT_EQ(CountLines(mav / "imu0/data.csv"), 1 + 121);
  EXPECT_EQ(CountLines(mav / "state_groundtruth_estimate0/data.csv"), 1 + 121);
  const cv::Mat img = cv::imread((mav / "cam1/data/1000000000300000000.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.cols, 752);
  EXPECT_EQ(img.rows, 480);
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(sd[0], 30.0);  // textured, not blank

  // Ground-truth rows have the 17 ASL columns.
  std::ifstream gt(mav / "state_groundtruth_estimate0/data.csv");
  std::string line;
  std::getline(gt, line);
  std::getline(gt, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 16);

  const ConfigNode imu = ConfigNode::LoadFile((mav / "imu0/sensor.yaml").string());
  double nd = 0, rate = 0;
  imu.Require("gyroscope_noise_density", &nd);
  imu.Require("rate_hz", &rate);
  EXPECT_DOUBLE_EQ(nd, 1.6968e-04);
  EXPECT_DOUBLE_EQ(rate, 200.0);
}

// The written camera sensor.yaml carries the same calibration as the real EuRoC file.
TEST(EurocWriter, CameraYamlMatchesTheRealEurocCalibration) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0/cam0/sensor.yaml");
  const fs::path dir = test::ScratchDir();
  SimOptions o = Short(1, 2);
  o.camera_rate_hz = 5.0;  // few images: only the yaml matters here
  WriteEurocSequence(o, dir.string());
  for (const char* cam : {"cam0", "cam1"}) {
    const ConfigNode ours = ConfigNode::LoadFile((dir / "mav0" / cam / "sensor.yaml").string());
    const ConfigNode real = ConfigNode::LoadFile(
        (test::SharedDir() / "data/euroc_v101_micro/mav0" / cam / "sensor.yaml").string());
    for (const char* key : {"intrinsics", "distortion_coefficients", "resolution"}) {
      std::vector<double> a, b;
      ours.Require(key, &a);
      real.Require(key, &b);
      ASSERT_EQ(a.size(), b.size()) << cam << " " << key;
      for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << cam << " " << key;
    }
    std::vector<double> ta, tb;
    ours.Child("T_BS").Require("data", &ta);
    real.Child("T_BS").Require("data", &tb);
    ASSERT_EQ(ta.size(), 16u);
    ASSERT_EQ(tb.size(), 16u);
    for (size_t i = 0; i < 16; ++i) EXPECT_NEAR(ta[i], tb[i], 1e-8) << cam;  // re-orthonormalized
    std::string model;
    ours.Require("distortion_model", &model);
    EXPECT_EQ(model, "radial-tangential");
  }
}

TEST(EurocWriter, BadOptionsAreConfigErrors) {
  SimOptions o = Short(1, 1);
  o.duration_s = -1.0;
  EXPECT_THROW(WriteEurocSequence(o, test::ScratchDir().string()), ConfigError);
  EXPECT_THROW(ParseTrajectoryKind("spiral"), ConfigError);
  EXPECT_EQ(ParseTrajectoryKind("loop"), TrajectoryKind::kLoop);
  SimOptions b;
  b.outlier_fraction = 2.0;
  EXPECT_NE(b.Check().find("outlier_fraction"), std::string::npos);
  EXPECT_EQ(SimOptions().Check(), "");
}

}  // namespace
}  // namespace dkvins::sim
