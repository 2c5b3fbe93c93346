#include "io/feature_track_reader.h"

#include <fstream>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "io/sensor_yaml.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

namespace fs = std::filesystem;

const char* kEqvio = "data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv";

TEST(FeatureTrackReader, RealEqvioLog) {
  DKVINS_REQUIRE_SHARED(kEqvio);
  const FeatureTrackLog log = ReadFeatureTrackCsv((test::SharedDir() / kEqvio).string());
  EXPECT_EQ(log.diagnostics.items().size(), 0u);
  EXPECT_EQ(log.imu.size(), 6001u);
  ASSERT_EQ(log.frames.size(), 601u);
  EXPECT_EQ(log.NumObservations(), 13316);
  EXPECT_EQ(log.meta.size(), 52u);

  std::set<FeatureId> ids;
  int max_len = 0;
  for (size_t i = 0; i < log.frames.size(); ++i) {
    const FeatureFrame& f = log.frames[i];
    EXPECT_GE(f.features.size(), 12u);
    EXPECT_LE(f.features.size(), 38u);
    // 20 Hz from t0 (t_abs is written with 17 significant digits: 0.1 us)
    EXPECT_NEAR(static_cast<double>(f.t - log.t0), 50e6 * static_cast<double>(i), 2e3) << i;
    for (size_t j = 0; j < f.features.size(); ++j) {
      const TrackedFeature& tf = f.features[j];
      ids.insert(tf.id);
      if (j) {
        EXPECT_LT(f.features[j - 1].id, tf.id);
      }
      EXPECT_NEAR(tf.uv0.x(), 458.654 * tf.xy0.x() + 367.215, 1e-9);
      EXPECT_NEAR(tf.uv0.y(), 457.296 * tf.xy0.y() + 248.375, 1e-9);
      EXPECT_FALSE(tf.has_right);
      max_len = std::max(max_len, tf.track_length);
    }
  }
  EXPECT_EQ(*ids.begin(), 1u);
  EXPECT_EQ(*ids.rbegin(), 307u);
  EXPECT_EQ(ids.size(), 307u);
  EXPECT_EQ(max_len, 280);
  // track_length increases by one from frame to frame for a continuing track
  for (size_t i = 1; i < log.frames.size(); ++i) {
    for (const auto& tf : log.frames[i].features) {
      for (const auto& prev : log.frames[i - 1].features)
        if (prev.id == tf.id) {
          EXPECT_EQ(tf.track_length, prev.track_length + 1);
        }
    }
  }
  const TrackedFeature& first = log.frames[0].features[0];
  EXPECT_EQ(first.id, 1u);
  EXPECT_EQ(first.track_length, 1);
  EXPECT_DOUBLE_EQ(first.xy0.x(), 0.24214458769801039);
  EXPECT_DOUBLE_EQ(first.xy0.y(), 0.29022359629266958);

  EXPECT_EQ(log.t0, 1403715273262143100);  // t0_abs = 1403715273.2621431 s, parsed exactly
  EXPECT_EQ(log.imu.front().t, log.frames.front().t);
  EXPECT_NEAR(log.imu.front().accel.x(), 9.0874956666666655, 1e-12);
  EXPECT_NEAR(log.imu.front().gyro.y(), 0.017453292519943295, 1e-15);
  for (size_t i = 1; i < log.imu.size(); ++i) EXPECT_GT(log.imu[i].t, log.imu[i - 1].t);
  EXPECT_NEAR(ToSeconds(log.imu.back().t - log.imu.front().t), 30.0, 1e-6);

  EXPECT_DOUBLE_EQ(log.intrinsics.fx, 458.654);
  EXPECT_DOUBLE_EQ(log.intrinsics.cy, 248.375);
  EXPECT_EQ(log.intrinsics.distortion, DistortionModel::kNone);

  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0/cam0/sensor.yaml");
  const CameraCalibration cam0 =
      ReadCameraSensorYaml((test::SharedDir() / "data/euroc_v101_micro/mav0/cam0/sensor.yaml").string());
  EXPECT_LT((log.T_B_C.Matrix() - cam0.T_B_C.Matrix()).cwiseAbs().maxCoeff(), 1e-6)
      << log.T_B_C.Matrix() << "\nvs\n" << cam0.T_B_C.Matrix();
}

std::string Header() {
  return "row_type,t_abs,t_rel,seq,frame_idx,landmark_id,gx,gy,gz,ax,ay,az,bgx,bgy,bgz,bax,bay,baz,u_norm,v_norm,"
         "key,value\n";
}
std::string Meta(const std::string& k, const std::string& v) { return "meta,,,,,,,,,,,,,,,,,,,," + k + "," + v + "\n"; }
std::string Imu(const std::string& t, const std::string& seq, const std::string& g = "0.1,0.2,0.3") {
  return "imu," + t + ",0," + seq + ",,," + g + ",9.8,0,0,0,0,0,0,0,0,,,,\n";
}
std::string Vis(const std::string& t, const std::string& seq, const std::string& fi, const std::string& id,
                const std::string& u = "0.1", const std::string& v = "-0.2") {
  return "vision_feature," + t + ",0," + seq + "," + fi + "," + id + ",,,,,,,,,,,,," + u + "," + v + ",,\n";
}
std::string AllMeta() {
  std::string s;
  for (auto [k, v] : std::vector<std::pair<std::string, std::string>>{{"camera_fx", "400"},
                                                                       {"camera_fy", "410"},
                                                                       {"camera_cx", "320"},
                                                                       {"camera_cy", "240"},
                                                                       {"T_ci_tx", "0.1"},
                                                                       {"T_ci_ty", "0"},
                                                                       {"T_ci_tz", "0"},
                                                                       {"T_ci_qw", "1"},
                                                                       {"T_ci_qx", "0"},
                                                                       {"T_ci_qy", "0"},
                                                                       {"T_ci_qz", "0"}})
    s += Meta(k, v);
  return s;  // 11 lines
}

TEST(FeatureTrackReader, DamagedLogWarnsWithLineNumbers) {
  const fs::path p = test::ScratchDir() / "log.csv";
  std::string s = Header() + AllMeta();  // lines 1..12
  s += Vis("10.0", "0", "0", "3");                    // 13
  s += Vis("10.0", "0", "0", "1");                    // 14 (unsorted: reader sorts)
  s += Vis("10.0", "0", "0", "1", "0.5");             // 15 duplicate id in frame
  s += Vis("10.0", "0", "0", "2", "abc");             // 16 text
  s += Vis("10.0", "0", "7", "4");                    // 17 frame_idx mismatch
  s += Imu("10.0", "1");                              // 18
  s += Imu("10.005", "2", "nan,0,0");                 // 19 NaN
  s += "imu,10.01,0,3,,,0.1,0.2\n";                   // 20 truncated
  s += "\n";                                          // 21 blank: skipped silently
  s += "gps,10.02,0,4,,,,,,,,,,,,,,,,,,\n";           // 22 unknown row_type
  s += Imu("10.01", "3");                             // 23
  s += Imu("10.01", "4");                             // 24 duplicate time
  s += Vis("10.05", "5", "1", "1");                   // 25
  s += Vis("10.05", "5", "1", "5");                   // 26
  std::ofstream(p) << s;
  const FeatureTrackLog log = ReadFeatureTrackCsv(p.string());
  const Diagnostics& d = log.diagnostics;
  for (int line : {15, 16, 17, 19, 20, 22, 24}) EXPECT_TRUE(d.Contains(fmt::format("log.csv:{}:", line))) << line;
  EXPECT_TRUE(d.Contains("log.csv:20: warning: expected 22 fields, got 8"));
  EXPECT_TRUE(d.Contains("log.csv:22: error: unknown row_type 'gps'"));
  EXPECT_TRUE(d.Contains("log.csv:15: warning: landmark 1 appears twice"));
  EXPECT_EQ(d.NumErrors(), 1);
  EXPECT_EQ(d.NumWarnings(), 6);
  ASSERT_EQ(log.frames.size(), 2u);
  ASSERT_EQ(log.frames[0].features.size(), 2u);
  EXPECT_EQ(log.frames[0].features[0].id, 1u);
  EXPECT_EQ(log.frames[0].features[1].id, 3u);
  EXPECT_DOUBLE_EQ(log.frames[0].features[0].xy0.x(), 0.1);  // the first of the duplicates is kept
  EXPECT_NEAR(log.frames[0].features[0].uv0.x(), 400 * 0.1 + 320, 1e-12);
  EXPECT_NEAR(log.frames[0].features[0].uv0.y(), 410 * -0.2 + 240, 1e-12);
  EXPECT_EQ(log.frames[1].features[0].track_length, 2);
  EXPECT_EQ(log.frames[1].features[1].track_length, 1);
  EXPECT_EQ(log.frames[1].num_new, 1);
  EXPECT_EQ(log.imu.size(), 2u);
  EXPECT_EQ(log.frames[1].t, 10'050'000'000);
  EXPECT_TRUE(log.T_B_C.t().isApprox(Vec3(0.1, 0, 0)));
}

TEST(FeatureTrackReader, MissingColumnsOrMetaThrowDataError) {
  const fs::path dir = test::ScratchDir();
  auto err = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    try {
      ReadFeatureTrackCsv((dir / name).string());
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = err("nocol.csv", "row_type,t_abs,seq\n");
  EXPECT_NE(e.find("nocol.csv:1: header has no column 'frame_idx'"), std::string::npos) << e;
  e = err("nometa.csv", Header() + Imu("1.0", "0"));
  EXPECT_NE(e.find("nometa.csv: missing meta key 'camera_fx'"), std::string::npos) << e;
  std::string badq = Header() + AllMeta();
  badq.replace(badq.find("T_ci_qw,1"), 9, "T_ci_qw,2");
  e = err("badq.csv", badq);
  EXPECT_NE(e.find("unit quaternion"), std::string::npos) << e;
  e = err("empty.csv", "");
  EXPECT_NE(e.find("empty.csv"), std::string::npos) << e;
  EXPECT_THROW(ReadFeatureTrackCsv((dir / "absent.csv").string()), DataError);
}

}  // namespace
}  // namespace dkvins::io
