#include "sim/euroc_writer.h"
#include "sim/camera_time_shift.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/euroc_calibration.h"
#include "sim/euroc_format.h"
#include "sim/imu_synth.h"
#include "sim/rolling_shutter.h"
#include "sim/scene.h"

namespace dkvins::sim {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

void MakeDir(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw DataError(p.string() + ": cannot create folder: " + ec.message());
}

std::uint64_t Mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t x = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull + (a << 6) + (a >> 2));
  x ^= x >> 31;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  return x;
}

}  // namespace

double ImageGain(const SimOptions& o, double t) {
  double g = 1.0;
  if (o.exposure_changes) g *= 1.0 + 0.35 * std::sin(2.0 * kPi * t / 7.0) + 0.15 * std::sin(2.0 * kPi * t / 2.3 + 1.0);
  if (o.exposure_jumps) {
    // Auto-exposure steps: the gain is held for 2 s, then jumps by a factor 2-3.2 (levels in
    // this order, repeated), so LK's brightness constancy breaks between two frames.
    static constexpr double kLevels[] = {1.0, 0.45, 1.4, 0.55, 1.6, 0.5};
    g *= kLevels[static_cast<long>(std::floor(std::max(0.0, t) / 2.0)) % 6];
  }
  if (o.low_light) g *= o.low_light_gain;
  return g;
}

void RenderFrame(const Renderer& renderer, const MotionModel& motion, const CameraCalibration& cal, const SimOptions& o,
                 double t, std::vector<float>* image) {
  const int n = o.blur_samples > 0 ? o.blur_samples
                                   : std::clamp(static_cast<int>(std::ceil(o.blur_exposure_ms / 2.0)), 3, 16);
  const bool blur = o.blur_exposure_ms > 0.0 && n > 1;
  if (!blur && !cal.rolling_shutter()) {
    renderer.Render(motion.State(t).T_W_B * cal.T_B_C, image);
    return;
  }
  image->assign(static_cast<size_t>(renderer.width()) * renderer.height(), 0.0f);
  const double exposure = 1e-3 * o.blur_exposure_ms;
  for (int j = 0; j < (blur ? n : 1); ++j) {
    const double tj = blur ? std::max(0.0, t + ((j + 0.5) / n - 0.5) * exposure) : t;
    const float w = blur ? 1.0f / n : 1.0f;
    if (cal.rolling_shutter()) {
      renderer.AccumulateRows(RowPoses(motion, cal, tj), w, image);  // sim/rolling_shutter.h
    } else {
      renderer.Accumulate(motion.State(tj).T_W_B * cal.T_B_C, w, image);
    }
  }
}

SimulatedSignals SimulateSignals(const SimOptions& o, const MotionModel& motion) {
  SimulatedSignals s;
  SimOptions oi = o;
  oi.imu_noise_model.rate_hz = o.imu_rate_hz;
  s.imu = SynthesizeImu(motion, oi, &s.gt);
  s.imu_noise = oi.imu_noise_model;
  s.cams = SimStereoRig(o.camera);
  for (auto& c : s.cams) c.rate_hz = o.camera_rate_hz;
  ApplyLineDelay(o, &s.cams);
  s.stamps = SampleTimes(o.start_time, o.duration_s, o.camera_rate_hz);
  s.written = CameraStamps(o, s.stamps);  // the camera's clock
  return s;
}

RenderResult RenderImages(const SimOptions& o, const MotionModel& motion, const SimulatedSignals& s,
                          const ImagePathFn& image_path, bool sixteen_bit, const StopToken* stop) {
  const Scene scene = o.scene == SceneKind::kLowTexture ? Scene::MakeLowTextureRoom(o.seed, o.texel_size_m)
                                                       : Scene::MakeRoom(o.seed, o.texel_size_m);
  const Renderer r0(scene, s.cams[0].camera), r1(scene, s.cams[1].camera);
  const Renderer* renderers[2] = {&r0, &r1};

  std::atomic<int> next{0}, done{0};
  std::mutex mu;
  std::string error;
  int last_percent = -1;
  const int n = static_cast<int>(s.stamps.size());
  // RLE strategy: ~3x faster than the default filter search at about the same size.
  const std::vector<int> png_params = {cv::IMWRITE_PNG_COMPRESSION, o.png_compression, cv::IMWRITE_PNG_STRATEGY,
                                       cv::IMWRITE_PNG_STRATEGY_RLE};
  auto worker = [&] {
    std::vector<float> ideal;
    cv::Mat wide;
    for (int k = next++; k < n; k = next++) {
      if (stop && stop->stop_requested()) {
        next = n;
        return;
      }
      try {
        const double t = ToSeconds(s.stamps[k] - o.start_time);
        for (int c = 0; c < 2; ++c) {
          RenderFrame(*renderers[c], motion, s.cams[c], o, t, &ideal);
          const double read = o.image_noise_sigma > 0.0 ? (o.low_light ? std::max(3.0, o.image_noise_sigma) : o.image_noise_sigma) : 0.0;
          const double shot = (o.image_noise_sigma > 0.0 && o.low_light) ? 0.5 : 0.0;
          std::vector<std::uint8_t> px =
              ApplySensorModel(ideal, ImageGain(o, t), read, shot, Mix(Mix(o.seed, static_cast<std::uint64_t>(k)), c));
          const cv::Mat img(renderers[c]->height(), renderers[c]->width(), CV_8UC1, px.data());
          if (sixteen_bit) img.convertTo(wide, CV_16UC1, 257.0);  // 0..255 -> 0..65535
          const std::string file = image_path(c, k);
          if (!cv::imwrite(file, sixteen_bit ? wide : img, png_params)) throw DataError(file + ": cannot write PNG");
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (error.empty()) error = e.what();
        next = n;
        return;
      }
      const int d = ++done;
      if (o.progress) {
        std::lock_guard<std::mutex> lock(mu);
        const int percent = static_cast<int>(100.0 * d / n);
        if (percent / 5 != last_percent / 5) {
          last_percent = percent;
          std::fprintf(stderr, "dkvins sim: %3d%% (%d/%d frames)\n", percent, d, n);
        }
      }
    }
  };
  const int num_threads = std::max(1, std::min(o.threads, n));
  std::vector<std::thread> pool;
  for (int i = 1; i < num_threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (!error.empty()) throw DataError(error);
  RenderResult r;
  r.interrupted = stop && stop->stop_requested() && done < n;
  r.frames = r.interrupted ? done.load() : n;
  return r;
}

WriteSummary FinishSummary(const RenderResult& r, const SimulatedSignals& s, std::chrono::steady_clock::time_point start) {
  WriteSummary w;
  w.interrupted = r.interrupted;
  w.num_frames = r.frames;
  w.num_imu = static_cast<int>(s.imu.size());
  w.render_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return w;
}

void MakeDirs(const std::filesystem::path& root, const std::vector<std::string>& subs) {
  for (const auto& sub : subs) MakeDir(root / sub);
}

WriteSummary WriteEurocSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop) {
  if (const std::string e = o.Check(); !e.empty()) throw ConfigError("simulator options: " + e);
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path mav = fs::path(out_dir) / "mav0";
  MakeDirs(mav, {"cam0/data", "cam1/data", "imu0", "state_groundtruth_estimate0"});

  const MotionModel motion(o);
  const SimulatedSignals s = SimulateSignals(o, motion);

  WriteBodyYaml((mav / "body.yaml").string());
  for (int c = 0; c < 2; ++c) {
    const std::string cam = "cam" + std::to_string(c);
    const std::string comment = o.camera == SimCamera::kRadtan
                                    ? "VI-Sensor " + cam + " (MT9M034), dkvins simulated"
                                    : "TUM-VI " + ToString(o.camera) + " fisheye " + cam + ", dkvins simulated";
    WriteCameraSensorYaml((mav / cam / "sensor.yaml").string(), s.cams[static_cast<size_t>(c)], comment);
  }
  WriteImuSensorYaml((mav / "imu0/sensor.yaml").string(), s.imu_noise, "VI-Sensor IMU (ADIS16448), dkvins simulated");
  WriteImuCsv((mav / "imu0/data.csv").string(), s.imu);
  WriteGroundTruthSensorYaml((mav / "state_groundtruth_estimate0/sensor.yaml").string());
  WriteGroundTruthCsv((mav / "state_groundtruth_estimate0/data.csv").string(), s.gt);
  WriteCameraCsv((mav / "cam0/data.csv").string(), s.written);
  WriteCameraCsv((mav / "cam1/data.csv").string(), s.written);

  const RenderResult r = RenderImages(o, motion, s, [&](int c, int k) {
    return (mav / (c == 0 ? "cam0/data" : "cam1/data") / (std::to_string(s.written[static_cast<size_t>(k)]) + ".png")).string();
  }, false, stop);
  return FinishSummary(r, s, t_start);
}

}  // namespace dkvins::sim
