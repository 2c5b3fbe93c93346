// dkvins sim: writes a simulated sequence (images, IMU, ground truth) in the EuRoC, TUM-VI or
// UZH-FPV layout or as a ROS bag (sim/layout_writers.h), or with --features-only the feature-level simulation.
// The sequence is written into OUT/sim.partial/ and its entries (mav0, ...) are renamed into OUT only once complete,
// so an interrupted simulation never leaves a folder that looks complete: SIGINT / SIGTERM remove
// the staging folder and exit 130 / 143; after SIGKILL only OUT/sim.partial is left.
#include <filesystem>
#include <iostream>
#include <memory>

#include "command_registry.h"
#include "core/error.h"
#include "core/stop_token.h"
#include "sim/euroc_writer.h"
#include "sim/layout_writers.h"
#include "sim/feature_sim.h"
#include "sim/motion_model.h"
#include "sim/sim_options.h"

namespace dkvins::app {
namespace {

struct SimArgs {
  std::string out;
  std::string trajectory = "easy";
  std::string camera = "radtan";
  std::string scene = "room";
  std::string layout = "euroc";
  sim::SimOptions o;
  bool no_noise = false, no_bias = false, no_gravity = false, features_only = false, quiet = false;
  unsigned seed = 1;
};

namespace fs = std::filesystem;

// OUT/sim.partial: where the sequence is written until it is complete.
class StagedSequence {
 public:
  explicit StagedSequence(const std::string& out) : out_(out), stage_(fs::path(out) / "sim.partial") {
    std::error_code ec;
    fs::remove_all(stage_, ec);  // a leftover of a killed simulation
    fs::create_directories(stage_, ec);
    if (ec) throw DataError(stage_.string() + ": cannot create folder: " + ec.message());
  }
  ~StagedSequence() {
    std::error_code ec;
    fs::remove_all(stage_, ec);  // nothing left behind when interrupted or failed
  }
  std::string dir() const { return stage_.string(); }
  // Moves the complete sequence's entries (OUT/mav0, ...) into place, replacing older ones.
  void Commit(const std::vector<std::string>& entries) {
    for (const std::string& e : entries) {
      const fs::path target = out_ / e;
      std::error_code ec;
      if (!fs::exists(stage_ / e, ec)) continue;
      fs::remove_all(target, ec);
      if (ec) throw DataError(target.string() + ": cannot replace: " + ec.message());
      fs::rename(stage_ / e, target, ec);
      if (ec) throw DataError(target.string() + ": cannot move the simulated sequence into place: " + ec.message());
    }
  }

 private:
  fs::path out_, stage_;
};

// Message and exit status of a simulation stopped by a signal.
int Interrupted(const std::string& out) {
  const int sig = ProcessStopToken().signal();
  std::cerr << "dkvins sim: interrupted by " << SignalName(sig) << "; nothing written to " << out
            << " (the partial sequence was removed)\n";
  return ExitStatusForSignal(sig);
}

CommandRegistrar reg("sim", [](CLI::App& app) -> std::function<int()> {
  auto a = std::make_shared<SimArgs>();
  CLI::App* c = app.add_subcommand("sim", "Simulate a stereo+IMU sequence in EuRoC ASL format");
  c->add_option("--out", a->out, "Output folder (gets mav0/...)")->required();
  c->add_option("--trajectory", a->trajectory, "easy | aggressive | loop")->capture_default_str();
  c->add_option("--camera", a->camera,
                "stereo lens model: radtan (EuRoC's 752x480 pinhole) | kb4 | ds | eucm (TUM-VI's 512x512 fisheye "
                "in that model)")
      ->capture_default_str();
  c->add_option("--layout", a->layout,
                "folder layout: euroc (mav0/ with sensor.yaml) | tumvi (mav0/ with mocap0/, dso/ Kalibr calibration, "
                "16-bit PNGs) | uzhfpv (left_images.txt, right_images.txt, imu.txt, groundtruth.txt, img/, Kalibr yaml) | "
                "rosbag (sim.bag with EuRoC's topics, camchain.yaml + imu.yaml, groundtruth.csv)")
      ->capture_default_str();
  c->add_option("--camera-rate", a->o.camera_rate_hz, "Camera frame rate in Hz")->capture_default_str();
  c->add_option("--imu-rate", a->o.imu_rate_hz, "IMU rate in Hz")->capture_default_str();
  c->add_option("--duration", a->o.duration_s, "Duration in seconds")->capture_default_str();
  c->add_option("--seed", a->seed, "Random seed (scene texture, phases, noise)")->capture_default_str();
  c->add_flag("--no-noise", a->no_noise, "No IMU noise, no image noise, no pixel noise");
  c->add_flag("--no-bias", a->no_bias, "Zero IMU biases (no initial bias, no random walk)");
  c->add_flag("--no-gravity", a->no_gravity, "Accelerometer without gravity (tests only)");
  c->add_option("--blur", a->o.blur_exposure_ms, "Motion-blur exposure time in ms (0 = off)")->capture_default_str();
  c->add_option("--blur-samples", a->o.blur_samples, "Sub-frames averaged for motion blur (0 = one per 2 ms)")->capture_default_str();
  c->add_flag("--low-light", a->o.low_light, "Dark, noisy images");
  c->add_flag("--exposure-changes", a->o.exposure_changes, "Smoothly varying image gain");
  c->add_flag("--exposure-jumps", a->o.exposure_jumps, "Image gain held for 2 s, then a step by 2-3.2x (auto-exposure)");
  c->add_option("--low-light-gain", a->o.low_light_gain, "Image gain of --low-light")->capture_default_str();
  c->add_option("--scene", a->scene, "room (textured) | low_texture (nearly uniform walls, floor, ceiling; textured boxes)")
      ->capture_default_str();
  c->add_option("--image-noise", a->o.image_noise_sigma, "Image noise sigma in grey levels")->capture_default_str();
  c->add_option("--threads", a->o.threads, "Render threads (output does not depend on it)")->capture_default_str();
  c->add_flag("--features-only", a->features_only, "Feature-level simulation only (no images)");
  c->add_option("--landmarks", a->o.num_landmarks, "Feature mode: number of landmarks")->capture_default_str();
  c->add_option("--pixel-noise", a->o.pixel_noise_sigma, "Feature mode: pixel noise sigma")->capture_default_str();
  c->add_option("--outliers", a->o.outlier_fraction, "Feature mode: outlier fraction")->capture_default_str();
  c->add_option("--cam-time-shift-ms", a->o.cam_time_shift_ms,
                 "Camera stamps written as true time + this (ms); IMU and ground truth keep the IMU clock")
      ->capture_default_str();
  c->add_option("--line-delay-us", a->o.line_delay_us,
                "Rolling shutter: rows exposed this many us apart, the centre row at the stamp (0 = global shutter; "
                "written as line_delay_s into the sensor.yaml, euroc layout only)")
      ->capture_default_str();
  c->add_flag("--quiet", a->quiet, "No progress output");
  return [c, a]() -> int {
    if (!c->parsed()) return 1;
    sim::SimOptions o = a->o;
    o.trajectory = sim::ParseTrajectoryKind(a->trajectory);
    o.camera = sim::ParseSimCamera(a->camera);
    o.scene = sim::ParseSceneKind(a->scene);
    o.seed = a->seed;
    if (a->no_noise) o.DisableNoise();
    if (a->no_bias) o.imu_bias = false;
    if (a->no_gravity) o.imu_gravity = false;
    o.progress = !a->quiet && !Globals().quiet;
    if (const std::string e = o.Check(); !e.empty()) throw ConfigError("dkvins sim: " + e);
    const sim::MotionModel motion(o);
    InstallStopSignalHandlers();
    const StopToken& stop = ProcessStopToken();
    StagedSequence stage(a->out);
    if (a->features_only) {
      const sim::FeatureSequence s = sim::SimulateFeatures(o);
      if (stop.stop_requested()) return Interrupted(a->out);
      sim::WriteFeatureSequence(s, stage.dir());
      if (stop.stop_requested()) return Interrupted(a->out);
      stage.Commit({"mav0"});
      size_t obs = 0;
      for (const auto& f : s.frames) obs += f.features.size();
      std::cout << "wrote " << s.frames.size() << " feature frames (" << obs << " observations), " << s.imu.size()
                << " IMU samples to " << a->out << "\n";
      return stop.signal() ? ExitStatusForSignal(stop.signal()) : 0;  // signalled after it was complete
    }
    const sim::SimLayout layout = sim::ParseSimLayout(a->layout);
    if (o.line_delay_us > 0.0 && layout != sim::SimLayout::kEuroc)
      throw ConfigError("dkvins sim: --line-delay-us needs --layout euroc (only its sensor.yaml carries line_delay_s)");
    const sim::WriteSummary w = sim::WriteSimSequence(o, layout, stage.dir(), &stop);
    if (w.interrupted || stop.stop_requested()) return Interrupted(a->out);
    stage.Commit(sim::LayoutEntries(layout));
    std::cout << "wrote " << w.num_frames << " stereo frames and " << w.num_imu << " IMU samples ("
              << sim::ToString(o.trajectory) << ", camera " << sim::ToString(o.camera) << ", mean speed " << motion.MeanSpeed() << " m/s, max rate "
              << motion.MaxAngularRate() << " rad/s, layout " << a->layout << ") to " << a->out << " in " << w.render_seconds << " s\n";
    return stop.signal() ? ExitStatusForSignal(stop.signal()) : 0;  // signalled after it was complete
  };
});

}  // namespace
}  // namespace dkvins::app
