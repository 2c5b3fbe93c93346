// Feature-level simulation (no images): landmarks on the room surfaces observed by the
// stereo rig along the trajectory, for back-end tests.
//
// Feature ids are landmark ids (landmarks[i].id == i + 1, stable across frames). An
// observation exists when the landmark is in front of cam0, projects inside the image and is
// not occluded; has_right likewise for cam1. Pixel noise (SimOptions::pixel_noise_sigma) is
// added to the raw pixel and the normalized coordinates are computed from the noisy pixel;
// outliers (SimOptions::outlier_fraction) replace the pixel by a uniform random one. With a line
// delay (SimOptions::line_delay_us) each observation is projected from the pose at its row's time
// (sim/rolling_shutter.h).
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/feature_frame.h"
#include "core/measurements.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

struct Landmark {
  FeatureId id = 0;
  Vec3 p_W = Vec3::Zero();
  int face = -1;  // scene face it lies on
};

struct FeatureSequence {
  std::vector<FeatureFrame> frames;       // at camera rate
  ImuSamples imu;                         // at IMU rate, over the same span
  std::vector<GroundTruthState> gt;       // at the IMU stamps (camera stamps are among them)
  std::vector<CameraCalibration> cameras; // {cam0, cam1}
  ImuNoise noise;
  std::vector<Landmark> landmarks;        // landmarks[id - 1]
  std::vector<std::vector<bool>> outlier; // outlier[frame][feature]: observation was replaced
  Timestamp start_time = 0;
  // Ground truth at a stamp of gt (exact match), or nullptr.
  const GroundTruthState* StateAt(Timestamp t) const;
};

// Throws ConfigError when o.Check() fails.
FeatureSequence SimulateFeatures(const SimOptions& o);

// OUT/mav0/{imu0, state_groundtruth_estimate0, cam0/sensor.yaml, cam1/sensor.yaml, body.yaml}
// as in WriteEurocSequence, plus OUT/mav0/features0/data.csv
// ("#timestamp [ns],id,u0,v0,x0,y0,has_right,u1,v1,x1,y1,track_length") and
// OUT/mav0/features0/landmarks.csv ("#id,x [m],y [m],z [m]"). Throws DataError.
void WriteFeatureSequence(const FeatureSequence& s, const std::string& out_dir);

}  // namespace dkvins::sim
