// Rolling-shutter simulation (sim/rolling_shutter.h): features projected from the pose at their
// row's time, rendered rows from their own pose, the line delay in the written sensor.yaml.
#include "sim/rolling_shutter.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/sensor_yaml.h"
#include "io/euroc_calibration.h"
#include "sim/feature_sim.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "support/test_paths.h"

namespace dkvins::sim {
namespace {

SimOptions RollingOpts(double line_delay_us) {
  SimOptions o;
  o.trajectory = TrajectoryKind::kAggressive;
  o.duration_s = 4.0;
  o.num_landmarks = 1500;
  o.DisableNoise();
  o.progress = false;
  o.line_delay_us = line_delay_us;
  return o;
}

TEST(RollingShutterSim, FeaturesReprojectExactlyFromThePoseAtTheirRowsTime) {
  const SimOptions o = RollingOpts(30.0);
  const FeatureSequence s = SimulateFeatures(o);
  const MotionModel motion(o);
  ASSERT_EQ(s.cameras.size(), 2u);
  for (const CameraCalibration& c : s.cameras) EXPECT_EQ(c.line_delay_s, 3e-5);
  double max_row_time_px = 0.0, max_stamp_px = 0.0;
  size_t checked = 0;
  for (const FeatureFrame& f : s.frames) {
    const double t = ToSeconds(f.t - o.start_time);
    for (const TrackedFeature& tf : f.features)
      for (int c = 0; c < (tf.has_right ? 2 : 1); ++c) {
        const CameraCalibration& cal = s.cameras[static_cast<size_t>(c)];
        const Vec2& uv = c ? tf.uv1 : tf.uv0;
        const Vec3& p_W = s.landmarks.at(tf.id - 1).p_W;
        Vec2 at_row, at_stamp;
        ASSERT_TRUE(cal.camera.Project((BodyPoseAt(motion, t + cal.RowTimeOffsetS(uv.y())) * cal.T_B_C).Inverse() * p_W,
                                       &at_row));
        ASSERT_TRUE(cal.camera.Project((BodyPoseAt(motion, t) * cal.T_B_C).Inverse() * p_W, &at_stamp));
        max_row_time_px = std::max(max_row_time_px, (at_row - uv).norm());
        max_stamp_px = std::max(max_stamp_px, (at_stamp - uv).norm());
        ++checked;
      }
  }
  EXPECT_GT(checked, 10000u);
  EXPECT_LT(max_row_time_px, 1e-6);
  EXPECT_GT(max_stamp_px, 2.0);  // aggressive motion: a 14 ms readout moves features by pixels
}

TEST(RollingShutterSim, ZeroLineDelayIsTheGlobalShutterSequence) {
  SimOptions o = RollingOpts(0.0);
  o.duration_s = 3.0;
  const FeatureSequence a = SimulateFeatures(o);
  EXPECT_FALSE(a.cameras[0].rolling_shutter());
  o.line_delay_us = 30.0;
  const FeatureSequence b = SimulateFeatures(o);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  // The static start (1 s) does not move: the first frame's features are the same.
  ASSERT_EQ(a.frames[0].features.size(), b.frames[0].features.size());
  for (size_t i = 0; i < a.frames[0].features.size(); ++i)
    EXPECT_LT((a.frames[0].features[i].uv0 - b.frames[0].features[i].uv0).norm(), 1e-9);
}

TEST(RollingShutterSim, WrittenSensorYamlCarriesTheLineDelay) {
  SimOptions o = RollingOpts(30.0);
  o.duration_s = 3.0;
  const auto dir = test::ScratchDir();
  WriteFeatureSequence(SimulateFeatures(o), dir.string());
  EXPECT_DOUBLE_EQ(io::ReadCameraSensorYaml((dir / "mav0/cam0/sensor.yaml").string()).line_delay_s, 3e-5);
  EXPECT_DOUBLE_EQ(io::ReadCameraSensorYaml((dir / "mav0/cam1/sensor.yaml").string()).line_delay_s, 3e-5);
}

TEST(RollingShutterSim, ReadoutLongerThanAFrameIsRefused) {
  SimOptions o = RollingOpts(150.0);  // 480 rows * 150 us = 72 ms > 50 ms at 20 Hz
  EXPECT_EQ(o.Check(), "");
  try {
    SimulateFeatures(o);
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("line delay 150 us"), std::string::npos) << e.what();
  }
  o.line_delay_us = -1.0;
  EXPECT_NE(o.Check().find("line_delay_us"), std::string::npos);
}

TEST(RollingShutterRenderer, EveryRowIsRenderedFromItsOwnPose) {
  const Scene scene = Scene::MakeRoom(4, 0.01);  // textured: a moved row shows other grey levels
  CameraCalibration cal = io::EurocCam0();
  cal.line_delay_s = 3e-5;
  const Renderer r(scene, cal.camera);
  const MotionModel motion(TrajectoryKind::kAggressive, 10.0, 1);
  const double t = 5.0;
  const std::vector<SE3> rows = RowPoses(motion, cal, t);
  ASSERT_EQ(rows.size(), 480u);
  std::vector<float> rolling(752u * 480u, 0.0f), same(752u * 480u, 0.0f), global;
  r.AccumulateRows(rows, 1.0f, &rolling);
  // One pose for every row: exactly Render.
  r.AccumulateRows(std::vector<SE3>(480, rows[240]), 1.0f, &same);
  r.Render(rows[240], &global);
  EXPECT_EQ(same, global);
  bool differs = false;
  for (int v : {0, 240, 479}) {
    std::vector<float> at_row;
    r.Render(BodyPoseAt(motion, t + cal.RowTimeOffsetS(v)) * cal.T_B_C, &at_row);
    for (int u = 0; u < 752; ++u) {
      const size_t i = static_cast<size_t>(v) * 752 + u;
      EXPECT_EQ(rolling[i], at_row[i]) << "row " << v << " u " << u;
      differs = differs || rolling[i] != global[i];
    }
  }
  EXPECT_TRUE(differs);  // the first and last rows see the scene from elsewhere
  std::vector<float> bad(752u * 480u, 0.0f);
  EXPECT_THROW(r.AccumulateRows(std::vector<SE3>(3), 1.0f, &bad), std::invalid_argument);
}

}  // namespace
}  // namespace dkvins::sim
