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

namespace {

constexpr double kMinDepth = 0.05;

// One frame's observations: which landmarks each camera sees, and their pixels with noise (or, for
// an outlier, a uniform position). The random draws come in a fixed order per landmark, from
// distributions that live for the whole sequence (std::normal_distribution keeps a spare draw).
class FrameObserver {
 public:
  FrameObserver(const SimOptions& o, const MotionModel& motion, const Scene& scene, std::mt19937_64* rng)
      : o_(o), motion_(motion), scene_(scene), rng_(*rng) {}

  // track[i]: landmark i's track length so far (0: not seen in the previous frame), updated.
  FeatureFrame Observe(Timestamp t, const std::vector<CameraCalibration>& cams, const std::vector<Landmark>& landmarks,
                       std::vector<int>* track, std::vector<bool>* outliers) {
    const double t_s = ToSeconds(t - o_.start_time);
    const SE3 T_W_B = motion_.State(t, o_.start_time).T_W_B;
    const SE3 T_W_C0 = T_W_B * cams[0].T_B_C, T_W_C1 = T_W_B * cams[1].T_B_C;
    FeatureFrame f;
    f.t = t;
    for (size_t i = 0; i < landmarks.size(); ++i) {
      Vec2 uv0, uv1;
      if (!Project(cams[0], T_W_C0, t_s, landmarks[i].p_W, &uv0)) {
        (*track)[i] = 0;
        continue;
      }
      TrackedFeature tf;
      tf.id = landmarks[i].id;
      tf.has_right = Project(cams[1], T_W_C1, t_s, landmarks[i].p_W, &uv1);
      const bool is_outlier = o_.outlier_fraction > 0.0 && U_(rng_) < o_.outlier_fraction;
      Perturb(cams[0].camera, is_outlier, &uv0);
      if (!cams[0].camera.UndistortToNormalized(uv0, &tf.xy0)) {
        (*track)[i] = 0;
        continue;
      }
      tf.uv0 = uv0;
      if (tf.has_right) {
        Perturb(cams[1].camera, is_outlier, &uv1);
        tf.has_right = cams[1].camera.UndistortToNormalized(uv1, &tf.xy1);
        tf.uv1 = uv1;
        if (!tf.has_right) tf.uv1 = tf.xy1 = Vec2::Zero();
      }
      tf.track_length = ++(*track)[i];
      f.features.push_back(tf);
      outliers->push_back(is_outlier);
    }
    return f;
  }

 private:
  // T_W_C: the pose of the image (global shutter) or of the point's row (rolling shutter).
  bool Project(const CameraCalibration& cal, SE3 T_W_C, double t, const Vec3& p_W, Vec2* uv) const {
    if (cal.rolling_shutter()) {
      if (!ProjectAtRowTime(motion_, cal, t, p_W, kMinDepth, uv, &T_W_C)) return false;
    } else {
      const Vec3 p_C = T_W_C.Inverse() * p_W;
      if (p_C.z() < kMinDepth || !cal.camera.Project(p_C, uv)) return false;
    }
    return cal.camera.InImage(*uv, 1.0) && scene_.Visible(T_W_C.t(), p_W, 1e-3);
  }

  void Perturb(const Camera& cam, bool is_outlier, Vec2* uv) {
    if (is_outlier) {
      *uv = Vec2(1.0 + U_(rng_) * (cam.width() - 3.0), 1.0 + U_(rng_) * (cam.height() - 3.0));
    } else if (o_.pixel_noise_sigma > 0.0) {
      const double a = N_(rng_), b = N_(rng_);
      *uv += o_.pixel_noise_sigma * Vec2(a, b);
    }
  }

  const SimOptions& o_;
  const MotionModel& motion_;
  const Scene& scene_;
  std::mt19937_64& rng_;
  std::normal_distribution<double> N_{0.0, 1.0};
  std::uniform_real_distribution<double> U_{0.0, 1.0};
};

}  // namespace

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

  FrameObserver observer(o, motion, scene, &rng);
  std::vector<int> track(s.landmarks.size(), 0);
  for (const Timestamp t : SampleTimes(o.start_time, o.duration_s, o.camera_rate_hz)) {
    std::vector<bool> outliers;
    s.frames.push_back(observer.Observe(t, s.cameras, s.landmarks, &track, &outliers));
    s.outlier.push_back(std::move(outliers));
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
