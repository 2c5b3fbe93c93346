// Simulated EuRoC ASL sequences on disk:
//   OUT/mav0/{cam0,cam1}/{data.csv, data/<t>.png, sensor.yaml}, imu0/{data.csv, sensor.yaml},
//   state_groundtruth_estimate0/{data.csv, sensor.yaml}, body.yaml.
// The same options give the same bytes, whatever the thread count.
#pragma once
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"
#include "core/lie.h"
#include "core/stop_token.h"
#include "sim/motion_model.h"
#include "sim/renderer.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

struct WriteSummary {
  int num_frames = 0;       // stereo frames
  int num_imu = 0;          // IMU samples
  double render_seconds = 0.0;
  bool interrupted = false;  // `stop` was requested: the images are incomplete (num_frames rendered)
};

// Image gain at time t (s since the start): exposure changes and low light (see SimOptions).
double ImageGain(const SimOptions& o, double t);

// Ideal (float) image of camera cal (at cal.T_B_C) at time t, with motion blur when
// o.blur_exposure_ms > 0 and, with cal.line_delay_s, every row at its own time (sim/rolling_shutter.h).
void RenderFrame(const Renderer& renderer, const MotionModel& motion, const CameraCalibration& cal, const SimOptions& o,
                 double t, std::vector<float>* image);

// What every layout writes (this file, sim/layout_writers.h): IMU, ground truth, rig, frame times.
struct SimulatedSignals {
  ImuSamples imu;
  std::vector<GroundTruthState> gt;       // the body (IMU) state at every IMU sample
  ImuNoise imu_noise;                     // rate_hz = o.imu_rate_hz
  std::vector<CameraCalibration> cams;    // cam0, cam1 (rate_hz = o.camera_rate_hz)
  std::vector<Timestamp> stamps;          // true frame times
  std::vector<Timestamp> written;         // the same as the camera's clock stamps them
};
SimulatedSignals SimulateSignals(const SimOptions& o, const MotionModel& motion);

struct RenderResult {
  int frames = 0;            // stereo frames written
  bool interrupted = false;  // `stop` was requested before all were
};
// Path of the image of camera c (0, 1) at frame k.
using ImagePathFn = std::function<std::string(int c, int k)>;
// Renders both cameras at every frame into image_path(c, k): 8-bit grey PNG, or 16-bit with
// sixteen_bit (grey * 257, so reading it back as 8 bits gives the same image). Throws DataError.
RenderResult RenderImages(const SimOptions& o, const MotionModel& motion, const SimulatedSignals& s,
                          const ImagePathFn& image_path, bool sixteen_bit, const StopToken* stop);
WriteSummary FinishSummary(const RenderResult& r, const SimulatedSignals& s, std::chrono::steady_clock::time_point start);
// Creates root/sub for each sub; DataError naming the folder on failure.
void MakeDirs(const std::filesystem::path& root, const std::vector<std::string>& subs);

// Throws ConfigError when o.Check() fails and DataError when a file cannot be written.
// With `stop`, rendering stops at the next frame once a stop is requested and the summary says
// interrupted: the folder is then incomplete, and the caller must remove it (`dkvins sim`
// writes into a staging folder and renames it into place only when complete).
WriteSummary WriteEurocSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop = nullptr);

}  // namespace dkvins::sim
