#include "sim/feature_sim.h"
#include "sim/camera_time_shift.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "io/euroc_calibration.h"
#include "sim/euroc_format.h"
#include "sim/imu_synth.h"
#include "sim/motion_model.h"
#include "sim/rolling_shutter.h"
#include "sim/scene.h"

namespace dkvins::sim {
namespace fs = std::filesystem;

const GroundTruthState* FeatureSequence::StateAt(Timestamp t) const {
  auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const GroundTruthState& g, Timestamp x) { return g.t < x; });
  return (it != gt.end() && it->t == t) ? &*it : nullptr;
}

FeatureSequence SimulateFeatures(const SimOptions& o) {
  if (const std::string e = o.Check(); !e.empty()) throw ConfigError("simulator options: " + e);
  FeatureSequence s;
  s.start_time = o.start_time;
  s.cameras = SimStereoRig(o.camera);
  for (auto& c : s.cameras) c.rate_hz = o.camera_rate_hz;
  ApplyLineDelay(o, &s.cameras);
  SimOptions oi = o;
  oi.imu_noise_model.rate_hz = o.imu_rate_hz;
  s.noise = oi.imu_noise_model;
  const MotionModel motion(o);
  s.imu = SynthesizeImu(motion, oi, &s.gt);

  // Geometry only: textures are not needed.
  const Scene scene = Scene::MakeRoomConstant();
  std::mt19937_64 rng(static_cast<std::uint64_t>(o.seed) * 0xD1B54A32D192ED03ull + 7);
  std::vector<Vec3> pts;
  std::vector<int> faces;
  scene.SamplePoints(o.num_landmarks, &rng, &pts, &faces);
  for (size_t i = 0; i < pts.size(); ++i) s.landmarks.push_back({static_cast<FeatureId>(i + 1), pts[i], faces[i]});

  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<int> track(s.landmarks.size(), 0);
  const std::vector<Timestamp> stamps = SampleTimes(o.start_time, o.duration_s, o.camera_rate_hz);

  constexpr double kMinDepth = 0.05;
  // T_W_C: the pose of the image (global shutter) or of the point's row (rolling shutter).
  auto observe = [&](const CameraCalibration& cal, SE3 T_W_C, double t, const Vec3& p_W, Vec2* uv) {
    if (cal.rolling_shutter()) {
      if (!ProjectAtRowTime(motion, cal, t, p_W, kMinDepth, uv, &T_W_C)) return false;
    } else {
      const Vec3 p_C = T_W_C.Inverse() * p_W;
      if (p_C.z() < kMinDepth || !cal.camera.Project(p_C, uv)) return false;
    }
    return cal.camera.InImage(*uv, 1.0) && scene.Visible(T_W_C.t(), p_W, 1e-3);
  };
  for (const Timestamp t : stamps) {
    const double t_s = ToSeconds(t - o.start_time);
    const SE3 T_W_B = motion.State(t, o.start_time).T_W_B;
    const SE3 T_W_C0 = T_W_B * s.cameras[0].T_B_C, T_W_C1 = T_W_B * s.cameras[1].T_B_C;
    FeatureFrame f;
    f.t = t;
    std::vector<bool> outl;
    for (size_t i = 0; i < s.landmarks.size(); ++i) {
      Vec2 uv0, uv1;
      if (!observe(s.cameras[0], T_W_C0, t_s, s.landmarks[i].p_W, &uv0)) {
        track[i] = 0;
        continue;
      }
      TrackedFeature tf;
      tf.id = s.landmarks[i].id;
      tf.has_right = observe(s.cameras[1], T_W_C1, t_s, s.landmarks[i].p_W, &uv1);
      const bool is_outlier = o.outlier_fraction > 0.0 && U(rng) < o.outlier_fraction;
      auto perturb = [&](const Camera& cam, Vec2* uv) {
        if (is_outlier) {
          *uv = Vec2(1.0 + U(rng) * (cam.width() - 3.0), 1.0 + U(rng) * (cam.height() - 3.0));
        } else if (o.pixel_noise_sigma > 0.0) {
          const double a = N(rng), b = N(rng);
          *uv += o.pixel_noise_sigma * Vec2(a, b);
        }
      };
      perturb(s.cameras[0].camera, &uv0);
      if (!s.cameras[0].camera.UndistortToNormalized(uv0, &tf.xy0)) {
        track[i] = 0;
        continue;
      }
      tf.uv0 = uv0;
      if (tf.has_right) {
        perturb(s.cameras[1].camera, &uv1);
        tf.has_right = s.cameras[1].camera.UndistortToNormalized(uv1, &tf.xy1);
        tf.uv1 = uv1;
        if (!tf.has_right) tf.uv1 = tf.xy1 = Vec2::Zero();
      }
      tf.track_length = ++track[i];
      f.features.push_back(tf);
      outl.push_back(is_outlier);
    }
    s.frames.push_back(std::move(f));
    s.outlier.push_back(std::move(outl));
  }
  ShiftCameraStamps(o, &s.frames);
  return s;
}

void WriteFeatureSequence(const FeatureSequence& s, const std::string& out_dir) {
  const fs::path mav = fs::path(out_dir) / "mav0";
  for (const char* sub : {"cam0", "cam1", "imu0", "state_groundtruth_estimate0", "features0"}) {
    std::error_code ec;
    fs::create_directories(mav / sub, ec);
    if (ec) throw DataError((mav / sub).string() + ": cannot create folder: " + ec.message());
  }
  WriteBodyYaml((mav / "body.yaml").string());
  WriteCameraSensorYaml((mav / "cam0/sensor.yaml").string(), s.cameras[0], "VI-Sensor cam0 (MT9M034), dkvins simulated");
  WriteCameraSensorYaml((mav / "cam1/sensor.yaml").string(), s.cameras[1], "VI-Sensor cam1 (MT9M034), dkvins simulated");
  WriteImuSensorYaml((mav / "imu0/sensor.yaml").string(), s.noise, "VI-Sensor IMU (ADIS16448), dkvins simulated");
  WriteImuCsv((mav / "imu0/data.csv").string(), s.imu);
  WriteGroundTruthSensorYaml((mav / "state_groundtruth_estimate0/sensor.yaml").string());
  WriteGroundTruthCsv((mav / "state_groundtruth_estimate0/data.csv").string(), s.gt);

  const std::string fpath = (mav / "features0/data.csv").string();
  std::ofstream f(fpath, std::ios::binary);
  if (!f) throw DataError(fpath + ": cannot open for writing");
  f << "#timestamp [ns],id,u0,v0,x0,y0,has_right,u1,v1,x1,y1,track_length\n";
  char buf[512];
  for (const FeatureFrame& fr : s.frames)
    for (const TrackedFeature& t : fr.features) {
      std::snprintf(buf, sizeof(buf), "%lld,%llu,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%d\n",
                    static_cast<long long>(fr.t), static_cast<unsigned long long>(t.id), t.uv0.x(), t.uv0.y(),
                    t.xy0.x(), t.xy0.y(), t.has_right ? 1 : 0, t.uv1.x(), t.uv1.y(), t.xy1.x(), t.xy1.y(),
                    t.track_length);
      f << buf;
    }
  if (!f) throw DataError(fpath + ": write failed");
  const std::string lpath = (mav / "features0/landmarks.csv").string();
  std::ofstream l(lpath, std::ios::binary);
  if (!l) throw DataError(lpath + ": cannot open for writing");
  l << "#id,x [m],y [m],z [m]\n";
  for (const Landmark& m : s.landmarks) {
    std::snprintf(buf, sizeof(buf), "%llu,%.17g,%.17g,%.17g\n", static_cast<unsigned long long>(m.id), m.p_W.x(),
                  m.p_W.y(), m.p_W.z());
    l << buf;
  }
  if (!l) throw DataError(lpath + ": write failed");
}

}  // namespace dkvins::sim
