// Simulated EuRoC ASL sequences on disk:
//   OUT/mav0/{cam0,cam1}/{data.csv, data/<t>.png, sensor.yaml}, imu0/{data.csv, sensor.yaml},
//   state_groundtruth_estimate0/{data.csv, sensor.yaml}, body.yaml.
// The same options give the same bytes, whatever the thread count.
#pragma once
#include <string>
#include <vector>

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

// Ideal (float) image of camera T_B_C at time t, with motion blur when o.blur_exposure_ms > 0.
void RenderFrame(const Renderer& renderer, const MotionModel& motion, const SE3& T_B_C, const SimOptions& o,
                 double t, std::vector<float>* image);

// Throws ConfigError when o.Check() fails and DataError when a file cannot be written.
// With `stop`, rendering stops at the next frame once a stop is requested and the summary says
// interrupted: the folder is then incomplete, and the caller must remove it (`dkvins sim`
// writes into a staging folder and renames it into place only when complete).
WriteSummary WriteEurocSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop = nullptr);

}  // namespace dkvins::sim
