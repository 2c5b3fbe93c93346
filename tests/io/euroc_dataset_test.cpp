#include "io/euroc_dataset.h"

#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/sensor_yaml.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

namespace fs = std::filesystem;

const char* kMicro = "data/euroc_v101_micro";

TEST(EurocDataset, RealMicroSlice) {
  DKVINS_REQUIRE_SHARED(kMicro);
  const EurocDataset ds = EurocDataset::Open((test::SharedDir() / kMicro).string());
  ASSERT_EQ(ds.frames().size(), 95u);
  EXPECT_EQ(ds.NumStereoPairs(), 95);
  EXPECT_TRUE(ds.is_stereo());
  // cam1/data.csv lists 4 stamps (lines 97-100) whose PNGs are absent.
  EXPECT_EQ(ds.diagnostics().NumWarnings(), 4);
  for (int line = 97; line <= 100; ++line)
    EXPECT_TRUE(ds.diagnostics().Contains(fmt::format("cam1/data.csv:{}: warning: image file", line))) << line;
  EXPECT_EQ(ds.frames().front().t, 1403715273262142976);
  EXPECT_EQ(ds.frames().back().t, 1403715277962142976);
  for (size_t i = 1; i < ds.frames().size(); ++i) EXPECT_GT(ds.frames()[i].t, ds.frames()[i - 1].t);
  for (const auto& f : ds.frames()) {
    EXPECT_NE(f.left_path.find(std::to_string(f.t)), std::string::npos);
    EXPECT_NE(f.right_path.find("cam1"), std::string::npos);
  }

  ASSERT_EQ(ds.cameras().size(), 2u);
  const CameraIntrinsics& k0 = ds.cameras()[0].camera.intrinsics();
  EXPECT_DOUBLE_EQ(k0.fx, 458.654);
  EXPECT_DOUBLE_EQ(k0.cy, 248.375);
  EXPECT_DOUBLE_EQ(ds.cameras()[1].camera.intrinsics().fx, 457.587);
  EXPECT_DOUBLE_EQ(ds.cameras()[1].camera.intrinsics().cx, 379.999);
  const SE3 T_C0_C1 = ds.cameras()[0].T_B_C.Inverse() * ds.cameras()[1].T_B_C;
  EXPECT_NEAR(T_C0_C1.t().norm(), 0.110, 0.001);
  EXPECT_GT(T_C0_C1.t().x(), 0.109);  // cam1 is to the right of cam0

  ASSERT_TRUE(ds.has_imu());
  EXPECT_EQ(ds.imu().size(), 29120u);
  EXPECT_EQ(ds.imu().front().t, 1403715273262142976);
  EXPECT_EQ(ds.imu().back().t, 1403715418857143040);
  EXPECT_NEAR(ds.imu().front().accel.x(), 9.0874956666666655, 1e-12);
  EXPECT_NEAR(ds.imu().front().gyro.z(), 0.07749261878854824, 1e-15);
  EXPECT_DOUBLE_EQ(ds.imu_noise().gyro_noise_density, 1.6968e-04);
  EXPECT_DOUBLE_EQ(ds.imu_noise().accel_random_walk, 3.0e-3);
  EXPECT_DOUBLE_EQ(ds.imu_noise().rate_hz, 200.0);

  ASSERT_EQ(ds.ground_truth().size(), 95u);
  EXPECT_NE(ds.ground_truth_path().find("groundtruth_openvins.csv"), std::string::npos);
  const GroundTruthState& g = ds.ground_truth().front();
  EXPECT_NEAR(g.T_W_B.t().x(), 0.878895, 1e-12);
  EXPECT_NEAR(g.T_W_B.so3().w(), Quat(0.069433, -0.824237, -0.106942, -0.551702).normalized().w(), 1e-12);
  EXPECT_NEAR(g.accel_bias.z(), 0.0309774, 1e-12);

  // IMU between two frames: t0 < t <= t1 at 200 Hz over 50 ms.
  const ImuSamples between = ds.ImuBetween(ds.frames()[0].t, ds.frames()[1].t);
  ASSERT_EQ(between.size(), 10u);
  EXPECT_GT(between.front().t, ds.frames()[0].t);
  EXPECT_LE(between.back().t, ds.frames()[1].t);
  EXPECT_TRUE(ds.ImuBetween(ds.frames()[1].t, ds.frames()[0].t).empty());

  cv::Mat l, r;
  Diagnostics d;
  ASSERT_TRUE(ds.LoadImages(ds.frames()[3], &l, &r, &d));
  EXPECT_EQ(l.type(), CV_8UC1);
  EXPECT_EQ(l.cols, 752);
  EXPECT_EQ(r.rows, 480);
  EXPECT_EQ(d.items().size(), 0u);

  // The mav0 folder itself is accepted too.
  EXPECT_EQ(EurocDataset::Open((test::SharedDir() / kMicro / "mav0").string()).frames().size(), 95u);
}

// A small synthetic EuRoC folder: n frames at 20 Hz, IMU at 200 Hz, which tests then damage.
struct FakeEuroc {
  fs::path root, mav0;
  std::vector<Timestamp> cam_t;
  std::vector<Timestamp> imu_t;
  static constexpr Timestamp kT0 = 1'000'000'000'000;

  explicit FakeEuroc(const fs::path& dir, int n = 6, bool stereo = true, bool imu = true) : root(dir), mav0(dir / "mav0") {
    CameraCalibration cal;  // EuRoC cam0 defaults
    for (int c = 0; c < (stereo ? 2 : 1); ++c) {
      const fs::path cam = mav0 / fmt::format("cam{}", c);
      fs::create_directories(cam / "data");
      cal.T_B_C.t() = Vec3(0.11 * c, 0, 0);
      WriteCameraSensorYaml((cam / "sensor.yaml").string(), cal);
      std::ofstream csv(cam / "data.csv");
      csv << "#timestamp [ns],filename\n";
      for (int i = 0; i < n; ++i) {
        const Timestamp t = kT0 + i * 50'000'000 + c * 200;  // cam1 stamps 200 ns off
        if (c == 0) cam_t.push_back(t);
        csv << t << "," << t << ".png\n";
        cv::imwrite((cam / "data" / fmt::format("{}.png", t)).string(), cv::Mat(480, 752, CV_8UC1, cv::Scalar(17 * i)));
      }
    }
    if (imu) {
      fs::create_directories(mav0 / "imu0");
      WriteImuSensorYaml((mav0 / "imu0/sensor.yaml").string(), ImuCalibration{});
      std::ofstream csv(mav0 / "imu0/data.csv");
      csv << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
             "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
      for (int i = 0; i < n * 10; ++i) {
        const Timestamp t = kT0 + i * 5'000'000;
        imu_t.push_back(t);
        csv << t << ",0.01,-0.02,0.03,9.81,0.1,-0.2\n";
      }
    }
  }
  fs::path Csv(const std::string& sensor) const { return mav0 / sensor / "data.csv"; }
  // Replaces 1-based line `line` of a sensor's data.csv (header is line 1).
  void SetLine(const std::string& sensor, int line, const std::string& text) const {
    std::ifstream in(Csv(sensor));
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    lines.at(static_cast<size_t>(line - 1)) = text;
    std::ofstream out(Csv(sensor));
    for (const auto& l : lines) out << l << "\n";
  }
  void AppendLine(const std::string& sensor, const std::string& text) const {
    std::ofstream(Csv(sensor), std::ios::app) << text << "\n";
  }
  std::string Open() const { return root.string(); }
};

TEST(EurocDataset, CleanSyntheticFolderHasNoWarnings) {
  const FakeEuroc f(test::ScratchDir());
  const EurocDataset ds = EurocDataset::Open(f.Open());
  EXPECT_EQ(ds.diagnostics().items().size(), 0u);
  EXPECT_EQ(ds.NumStereoPairs(), 6);
  EXPECT_EQ(ds.imu().size(), 60u);
  EXPECT_TRUE(ds.ground_truth().empty());
  EXPECT_TRUE(ds.ground_truth_path().empty());
  cv::Mat l, r;
  ASSERT_TRUE(ds.LoadImages(ds.frames()[2], &l, &r));
  EXPECT_EQ(l.at<uint8_t>(10, 10), 34);
}

// `dkvins run --calib`: the calibration comes from the options (no sensor.yaml read), the image
// stamps move onto the IMU clock by the camera time shift.
TEST(EurocDataset, ExternalCalibrationReplacesSensorYamlAndShiftsImageStamps) {
  const FakeEuroc f(test::ScratchDir());
  fs::remove(f.mav0 / "cam0/sensor.yaml");
  fs::remove(f.mav0 / "cam1/sensor.yaml");
  fs::remove(f.mav0 / "imu0/sensor.yaml");
  EXPECT_THROW(EurocDataset::Open(f.Open()), DataError);  // without them the folder is refused
  CameraIntrinsics k;  // a double-sphere camera for the 752x480 images
  k.fx = 350.0;
  k.fy = 349.0;
  k.distortion = DistortionModel::kDoubleSphere;
  k.coeffs = {-0.24, 0.57};
  EurocReadOptions o;
  o.cameras = {CameraCalibration{Camera(k), SE3(), 20.0}, CameraCalibration{Camera(k), SE3(Quat::Identity(), Vec3(0.1, 0, 0)), 20.0}};
  o.has_imu_noise = true;
  o.imu_noise.gyro_noise_density = 0.000282;
  o.cam_time_shift_ns = -16'684'572;  // UZH-FPV's timeshift_cam_imu
  const EurocDataset ds = EurocDataset::Open(f.Open(), o);
  ASSERT_EQ(ds.cameras().size(), 2u);
  EXPECT_EQ(ds.cameras()[0].camera.intrinsics().distortion, DistortionModel::kDoubleSphere);
  EXPECT_EQ(ds.cameras()[1].T_B_C.t().x(), 0.1);
  EXPECT_EQ(ds.imu_noise().gyro_noise_density, 0.000282);
  ASSERT_EQ(ds.frames().size(), 6u);
  EXPECT_EQ(ds.frames()[2].t, f.cam_t[2] - 16'684'572);
  EXPECT_EQ(ds.NumStereoPairs(), 6);               // both cameras shifted alike
  EXPECT_EQ(ds.imu().front().t, f.imu_t.front());  // the IMU clock is the reference
  // One external camera: the folder runs mono even though it has cam1.
  o.cameras.pop_back();
  EXPECT_EQ(EurocDataset::Open(f.Open(), o).cameras().size(), 1u);
}

TEST(EurocDataset, DuplicateAndOutOfOrderImageStampsAreDropped) {
  const FakeEuroc f(test::ScratchDir());
  // line 4 (frame 2) duplicates frame 1's stamp; line 6 (frame 4) jumps back before frame 3
  f.SetLine("cam0", 4, fmt::format("{},{}.png", f.cam_t[1], f.cam_t[2]));
  f.SetLine("cam0", 6, fmt::format("{},{}.png", f.cam_t[0] + 1, f.cam_t[4]));
  const EurocDataset ds = EurocDataset::Open(f.Open());
  EXPECT_TRUE(ds.diagnostics().Contains("cam0/data.csv:4: warning: timestamp")) << ds.diagnostics().items()[0].ToString();
  EXPECT_TRUE(ds.diagnostics().Contains("duplicates"));
  EXPECT_TRUE(ds.diagnostics().Contains("cam0/data.csv:6: warning: timestamp"));
  EXPECT_TRUE(ds.diagnostics().Contains("is before"));
  EXPECT_EQ(ds.frames().size(), 4u);
  EXPECT_EQ(ds.NumStereoPairs(), 4);  // unmatched cam1 frames are reported, not paired by index
  EXPECT_TRUE(ds.diagnostics().Contains("has no cam0 partner"));
  for (const auto& fr : ds.frames()) EXPECT_NE(fr.right_path.find(std::to_string(fr.t + 200)), std::string::npos);
}

TEST(EurocDataset, ImuDefectsAreDroppedWithFileAndLine) {
  const FakeEuroc f(test::ScratchDir());
  f.SetLine("imu0", 5, fmt::format("{},nan,0,0,9.8,0,0", f.imu_t[3]));             // NaN
  f.SetLine("imu0", 8, fmt::format("{},0,0,0,9.8,0,inf", f.imu_t[6]));             // Inf
  f.SetLine("imu0", 10, fmt::format("{},0,0,0,5000,0,0", f.imu_t[8]));             // absurd accel
  f.SetLine("imu0", 12, fmt::format("{},300,0,0,9.8,0,0", f.imu_t[10]));           // absurd gyro
  f.SetLine("imu0", 14, fmt::format("{},0,0,0,9.8", f.imu_t[12]));                 // truncated line
  f.SetLine("imu0", 16, fmt::format("{},0,zero,0,9.8,0,0", f.imu_t[14]));          // text
  f.SetLine("imu0", 18, fmt::format("{},0,0,0,9.8,0,0", f.imu_t[2]));              // out of order
  f.SetLine("imu0", 20, fmt::format("{},0,0,0,9.8,0,0", f.imu_t[17]));             // duplicate of line 19
  f.SetLine("imu0", 22, fmt::format("{}x,0,0,0,9.8,0,0", f.imu_t[20]));            // bad timestamp
  const EurocDataset ds = EurocDataset::Open(f.Open());
  const Diagnostics& d = ds.diagnostics();
  for (int line : {5, 8, 10, 12, 14, 16, 18, 20, 22})
    EXPECT_TRUE(d.Contains(fmt::format("imu0/data.csv:{}: warning:", line))) << line;
  EXPECT_TRUE(d.Contains("imu0/data.csv:5: warning: column 2 is not finite"));
  EXPECT_TRUE(d.Contains("imu0/data.csv:10: warning: |accel|"));
  EXPECT_TRUE(d.Contains("imu0/data.csv:12: warning: |gyro|"));
  EXPECT_TRUE(d.Contains("imu0/data.csv:14: warning: expected 7 columns, got 5"));
  EXPECT_TRUE(d.Contains("imu0/data.csv:16: warning: column 3 ('zero') is not a number"));
  EXPECT_EQ(ds.imu().size(), 60u - 9u);
  for (size_t i = 1; i < ds.imu().size(); ++i) EXPECT_GT(ds.imu()[i].t, ds.imu()[i - 1].t);
  for (const auto& s : ds.imu()) EXPECT_TRUE(s.accel.allFinite() && s.gyro.allFinite());
}

TEST(EurocDataset, ImuGapIsReportedWithItsLength) {
  const FakeEuroc f(test::ScratchDir());
  {
    // remove IMU lines 31..34 (4 samples): a 25 ms gap before line 35
    std::ifstream in(f.Csv("imu0"));
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    lines.erase(lines.begin() + 30, lines.begin() + 34);
    std::ofstream out(f.Csv("imu0"));
    for (const auto& l : lines) out << l << "\n";
  }
  EurocDataset ds = EurocDataset::Open(f.Open());
  EXPECT_TRUE(ds.diagnostics().Contains("imu0/data.csv:31: warning: IMU gap of 25.0 ms")) << ds.diagnostics().items().size();
  EXPECT_EQ(ds.diagnostics().NumWarnings(), 1);
  EurocReadOptions opt;
  opt.imu_gap_factor = 6.0;  // 25 ms < 6 * 5 ms: no warning
  EXPECT_EQ(EurocDataset::Open(f.Open(), opt).diagnostics().NumWarnings(), 0);
}

TEST(EurocDataset, MissingImageRowIsSkipped) {
  const FakeEuroc f(test::ScratchDir());
  fs::remove(f.mav0 / "cam1/data" / fmt::format("{}.png", f.cam_t[2] + 200));
  fs::remove(f.mav0 / "cam0/data" / fmt::format("{}.png", f.cam_t[4]));
  const EurocDataset ds = EurocDataset::Open(f.Open());
  EXPECT_TRUE(ds.diagnostics().Contains("cam1/data.csv:4: warning: image file"));
  EXPECT_TRUE(ds.diagnostics().Contains("cam0/data.csv:6: warning: image file"));
  EXPECT_EQ(ds.frames().size(), 5u);
  EXPECT_EQ(ds.NumStereoPairs(), 4);  // frame 2 stays, as mono
  EXPECT_FALSE(ds.frames()[2].has_right);
  EXPECT_TRUE(ds.diagnostics().Contains("frame kept as mono"));
}

TEST(EurocDataset, CorruptTruncatedAndWrongSizeImagesFailCleanly) {
  const FakeEuroc f(test::ScratchDir());
  const fs::path p1 = f.mav0 / "cam0/data" / fmt::format("{}.png", f.cam_t[1]);
  const fs::path p2 = f.mav0 / "cam1/data" / fmt::format("{}.png", f.cam_t[2] + 200);
  const fs::path p3 = f.mav0 / "cam0/data" / fmt::format("{}.png", f.cam_t[3]);
  std::ofstream(p1, std::ios::binary) << "this is not a png at all";
  {
    cv::Mat noise(480, 752, CV_8UC1);
    cv::randu(noise, 0, 255);
    std::vector<uchar> buf;
    cv::imencode(".png", noise, buf);
    std::ofstream(p2, std::ios::binary).write(reinterpret_cast<const char*>(buf.data()),
                                              static_cast<std::streamsize>(buf.size() / 2));
  }
  cv::imwrite(p3.string(), cv::Mat(240, 376, CV_8UC1, cv::Scalar(0)));
  const EurocDataset ds = EurocDataset::Open(f.Open());
  cv::Mat l, r;
  Diagnostics d;
  EXPECT_FALSE(ds.LoadImages(ds.frames()[1], &l, &r, &d));
  EXPECT_TRUE(l.empty());
  EXPECT_TRUE(d.Contains(p1.filename().string() + ": warning: cannot read image"));
  EXPECT_FALSE(ds.LoadImages(ds.frames()[2], &l, &r, &d));
  EXPECT_TRUE(r.empty());
  EXPECT_TRUE(d.Contains(p2.filename().string() + ": warning: cannot read image")) << d.items().back().ToString();
  EXPECT_FALSE(ds.LoadImages(ds.frames()[3], &l, &r, &d));
  EXPECT_TRUE(d.Contains(p3.filename().string() + ": warning: image is 376x240, calibration says 752x480"));
  EXPECT_TRUE(ds.LoadImages(ds.frames()[0], &l, &r, nullptr));
}

TEST(EurocDataset, MonoAndNoImu) {
  const FakeEuroc f(test::ScratchDir(), 4, /*stereo=*/false, /*imu=*/false);
  const EurocDataset ds = EurocDataset::Open((f.root / "mav0").string());
  EXPECT_FALSE(ds.is_stereo());
  EXPECT_FALSE(ds.has_imu());
  EXPECT_EQ(ds.frames().size(), 4u);
  EXPECT_EQ(ds.NumStereoPairs(), 0);
  EXPECT_TRUE(ds.imu().empty());
  cv::Mat l, r;
  EXPECT_TRUE(ds.LoadImages(ds.frames()[0], &l, &r));
  EXPECT_TRUE(r.empty());
}

TEST(EurocDataset, GroundTruthAslFormatPreferred) {
  const FakeEuroc f(test::ScratchDir());
  const fs::path gt = f.mav0 / "state_groundtruth_estimate0";
  fs::create_directories(gt);
  std::ofstream(gt / "groundtruth_openvins.csv") << "#time(ns),px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n"
                                                 << f.cam_t[0] << ",9,9,9,1,0,0,0,0,0,0,0,0,0,0,0,0\n";
  {
    std::ofstream asl(gt / "data.csv");
    asl << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
           "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
           "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    asl << f.cam_t[0] << ",1,2,3,0,1,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.4,0.5,0.6\n";
    asl << f.cam_t[1] << ",1,2,3,0.5,0.5,0.5,0.5,0.1,0.2,0.3,0.01,0.02,0.03,0.4,0.5\n";  // 16 columns
    asl << f.cam_t[2] << ",1,2,3,0.9,0.9,0.9,0.9,0.1,0.2,0.3,0.01,0.02,0.03,0.4,0.5,0.6\n";  // |q| = 1.8
    asl << f.cam_t[3] << ",1,2,3,0.5,0.5,0.5,0.5,0.1,0.2,0.3,0.01,0.02,0.03,0.4,0.5,0.6\n";
  }
  const EurocDataset ds = EurocDataset::Open(f.Open());
  ASSERT_EQ(ds.ground_truth().size(), 2u);
  EXPECT_NE(ds.ground_truth_path().find("data.csv"), std::string::npos);
  const GroundTruthState& g = ds.ground_truth()[0];
  EXPECT_EQ(g.t, f.cam_t[0]);
  EXPECT_TRUE(g.T_W_B.t().isApprox(Vec3(1, 2, 3)));
  EXPECT_NEAR(std::abs(g.T_W_B.so3().x()), 1.0, 1e-12);
  EXPECT_TRUE(g.v_W.isApprox(Vec3(0.1, 0.2, 0.3)));
  EXPECT_TRUE(g.gyro_bias.isApprox(Vec3(0.01, 0.02, 0.03)));
  EXPECT_TRUE(g.accel_bias.isApprox(Vec3(0.4, 0.5, 0.6)));
  EXPECT_TRUE(ds.diagnostics().Contains("state_groundtruth_estimate0/data.csv:3: warning: expected 17 columns"));
  EXPECT_TRUE(ds.diagnostics().Contains("state_groundtruth_estimate0/data.csv:4: warning: quaternion norm"));
}

std::string DataErrorOf(const std::string& dir) {
  try {
    EurocDataset::Open(dir);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(EurocDataset, MissingEssentialsAndMalformedYamlThrowDataError) {
  const fs::path dir = test::ScratchDir();
  EXPECT_NE(DataErrorOf((dir / "nothing").string()).find("nothing: no mav0/cam0"), std::string::npos);
  {
    const FakeEuroc f(dir / "a");
    fs::remove(f.mav0 / "cam0/sensor.yaml");
    EXPECT_NE(DataErrorOf(f.Open()).find("cam0/sensor.yaml: missing"), std::string::npos);
  }
  {
    const FakeEuroc f(dir / "b");
    fs::remove(f.mav0 / "imu0/sensor.yaml");
    EXPECT_NE(DataErrorOf(f.Open()).find("imu0/sensor.yaml: missing"), std::string::npos);
  }
  {
    const FakeEuroc f(dir / "c");
    std::ofstream(f.mav0 / "cam1/sensor.yaml") << "%YAML:1.0\nT_BS:\n  rows: 4\n  data: [1, 0, 0\nrate_hz: 20\n";
    const std::string e = DataErrorOf(f.Open());
    EXPECT_NE(e.find("cam1/sensor.yaml: line"), std::string::npos) << e;
  }
  {
    const FakeEuroc f(dir / "d");
    std::ofstream(f.mav0 / "cam0/sensor.yaml") << "%YAML:1.0\nsensor_type: camera\nrate_hz: 20\n";
    const std::string e = DataErrorOf(f.Open());
    EXPECT_NE(e.find("cam0/sensor.yaml: key 'T_BS'"), std::string::npos) << e;
  }
  {
    const FakeEuroc f(dir / "e");
    fs::remove(f.Csv("cam0"));
    EXPECT_NE(DataErrorOf(f.Open()).find("cam0/data.csv"), std::string::npos);
  }
  {
    const FakeEuroc f(dir / "f");
    std::ofstream(f.Csv("cam0")) << "#timestamp [ns],filename\ngarbage\n";
    const std::string e = DataErrorOf(f.Open());
    EXPECT_NE(e.find("no usable image rows"), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace dkvins::io
