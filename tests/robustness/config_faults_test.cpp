// Case 6 of issue 7: malformed sensor.yaml files and run configs. Each damaged copy must stop
// `dkvins run` before any processing with exit status 2 and one line "dkvins: error: FILE: ..."
// naming the file and the key (or the YAML line).
#include <gtest/gtest.h>

#include <fstream>

#include "fault_injection.h"
#include "support/test_paths.h"

namespace dkvins::robustness {
namespace {

struct YamlFault {
  const char* name;
  const char* file;     // relative to mav0/, or "CONFIG" for the run config
  const char* from;     // replaced text ("" = replace the whole file)
  const char* to;
  const char* message;  // expected in stderr after "dkvins: error: "
};

std::ostream& operator<<(std::ostream& os, const YamlFault& f) { return os << f.name; }

class ConfigFaults : public ::testing::TestWithParam<YamlFault> {};

TEST_P(ConfigFaults, ExitTwoNamingFileAndKey) {
  const YamlFault& f = GetParam();
  const fs::path dir = test::ScratchDir();
  sim::SimOptions o = DefaultSimOptions();
  o.duration_s = 4;
  o.num_landmarks = 200;
  WriteSimSequence(o, dir / "seq");
  const fs::path config = dir / "config.yaml";
  fs::copy_file(test::SourceDir() / "configs/euroc/stereo_imu.yaml", config);
  const fs::path target = std::string(f.file) == "CONFIG" ? config : dir / "seq/mav0" / f.file;
  std::string text;
  {
    std::ifstream in(target);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  if (std::string(f.from).empty()) {
    text = f.to;
  } else {
    const size_t at = text.find(f.from);
    ASSERT_NE(at, std::string::npos) << target << " lacks '" << f.from << "'";
    text.replace(at, std::string(f.from).size(), f.to);
  }
  std::ofstream(target, std::ios::trunc) << text;

  const CliResult r = RunPipeline(dir / "seq", dir / "out", config.string());
  EXPECT_FALSE(r.crashed) << r.Describe();
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  const std::string expected = "dkvins: error: " + target.string() + ": " + f.message;
  EXPECT_NE(r.err.find(expected), std::string::npos) << "expected '" << expected << "'\n" << r.Describe();
  EXPECT_FALSE(fs::exists(dir / "out/trajectory.tum")) << "a failed run must not leave a trajectory";
}

const YamlFault kFaults[] = {
    {"CamMissingIntrinsics", "cam0/sensor.yaml", "intrinsics: [", "intrinsix: [", "key 'intrinsics': required key is missing"},
    {"CamResolutionNotNumbers", "cam0/sensor.yaml", "[752, 480]", "[abc, 480]", "key 'resolution'"},
    {"CamMatrix15Numbers", "cam0/sensor.yaml", "0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 1.0]",
     "key 'T_BS': expected a 4x4 matrix (16 numbers), got 15 numbers"},
    {"CamRotationNotOrthonormal", "cam0/sensor.yaml", "data: [0.", "data: [0.5", "key 'T_BS': rotation block is not orthonormal"},
    {"Cam1MatrixRows3", "cam1/sensor.yaml", "rows: 4", "rows: 3", "key 'T_BS': 'rows' must be 4"},
    {"CamUnknownModel", "cam0/sensor.yaml", "pinhole", "fisheye9", "key 'camera_model': expected pinhole, ds or eucm, got 'fisheye9'"},
    {"CamNanDistortion", "cam0/sensor.yaml", "distortion_coefficients: [", "distortion_coefficients: [nan, ",
     "key 'distortion_coefficients'"},
    {"CamYamlSyntax", "cam0/sensor.yaml", "resolution: [752, 480]", "resolution: [752, 480", "line 17: malformed YAML"},
    {"ImuMissingNoise", "imu0/sensor.yaml", "gyroscope_noise_density", "gyro_noise",
     "key 'gyroscope_noise_density': required key is missing"},
    {"ImuNegativeRate", "imu0/sensor.yaml", "rate_hz: 200", "rate_hz: -5", "key 'rate_hz': rate_hz must be a positive number"},
    {"ImuEmptyFile", "imu0/sensor.yaml", "", "", "key 'T_BS': required key is missing"},
    {"ImuCsvNoUsableRow", "imu0/data.csv", "", "#timestamp\n1,2,3\n", "no usable IMU rows"},
    {"FeaturesNoUsableRow", "features0/data.csv", "", "garbage\n", "no usable feature rows"},
    {"ConfigUnknownKey", "CONFIG", "estimator:\n", "estimator:\n  bogus: 1\n", "unknown key 'estimator.bogus'"},
    {"ConfigWrongType", "CONFIG", "window_size: 7", "window_size: ten", "key 'estimator.window_size': expected integer"},
    {"ConfigBadEnum", "CONFIG", "mode: stereo_imu", "mode: foo", "key 'estimator.mode': unknown sensor mode 'foo'"},
    {"ConfigYamlSyntax", "CONFIG", "", "estimator: [1, 2\n", "line 2: malformed YAML"},
};

INSTANTIATE_TEST_SUITE_P(DamagedConfigs, ConfigFaults, ::testing::ValuesIn(kFaults),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ConfigFaultsCli, MissingConfigFileAndMissingOption) {
  const fs::path dir = test::ScratchDir();
  const CliResult missing = RunPipeline(dir / "nowhere", dir / "out", (dir / "no_such.yaml").string());
  EXPECT_EQ(missing.exit_code, 2) << missing.Describe();
  EXPECT_NE(missing.err.find("no_such.yaml: cannot open file"), std::string::npos) << missing.Describe();
  // Command-line usage errors: exit 2 (bad input or usage) and one `dkvins: error:` line naming the option.
  const CliResult usage = RunDkvins({"run", "--dataset", "x", "--out", "y"}, dir / "usage");
  EXPECT_EQ(usage.exit_code, 2) << usage.Describe();
  EXPECT_NE(usage.err.find("dkvins: error: --config is required"), std::string::npos) << usage.Describe();
}

// Found by fuzz_sensor_yaml: a {rows, cols, data} matrix whose data is a scalar escapes as a
// yaml-cpp exception (exit 3, "unexpected error") instead of a ConfigError naming the key.
// Cause: core/config.cpp ReadNumberList assigns `data = n["data"]` through a YAML::Node alias
// of `n`, overwriting it. Documented in docs/robustness.md (known issues).
TEST(ConfigFaultsCli, MatrixWithScalarData) {
  const fs::path dir = test::ScratchDir();
  sim::SimOptions o = DefaultSimOptions();
  o.duration_s = 3;
  o.num_landmarks = 200;
  WriteSimSequence(o, dir / "seq");
  const fs::path yaml = dir / "seq/mav0/cam0/sensor.yaml";
  std::string text;
  {
    std::ifstream in(yaml);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t a = text.find("T_BS:"), b = text.find("rate_hz:");
  ASSERT_TRUE(a != std::string::npos && b != std::string::npos && a < b);
  text.replace(a, b - a, "T_BS:\n  cols: 4\n  rows: 4\n  data: pinhole\n");
  std::ofstream(yaml, std::ios::trunc) << text;
  const CliResult r = RunPipeline(dir / "seq", dir / "out", "configs/euroc/stereo_imu.yaml");
  EXPECT_FALSE(r.crashed) << r.Describe();
  EXPECT_EQ(r.exit_code, 2) << r.Describe();
  EXPECT_NE(r.err.find("key 'T_BS'"), std::string::npos) << r.Describe();
}

TEST(ConfigFaultsCli, EmptyConfigUsesDefaults) {
  // Every config key is optional: an empty file runs with the documented defaults.
  const fs::path dir = test::ScratchDir();
  sim::SimOptions o = DefaultSimOptions();
  o.duration_s = 3;
  o.num_landmarks = 300;
  WriteSimSequence(o, dir / "seq");
  std::ofstream(dir / "empty.yaml") << "";
  const CliResult r = RunPipeline(dir / "seq", dir / "out", (dir / "empty.yaml").string());
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  ReadFiniteTrajectory(dir / "out/trajectory.tum");
}

}  // namespace
}  // namespace dkvins::robustness
