// Runs an estimator over a feature-level simulated sequence the way the runner does (the IMU up
// to each frame, image-plane velocities filled), for the back-end tests.
#pragma once
#include "backend/estimator.h"
#include "backend/vio_estimator.h"
#include "eval/metrics.h"
#include "core/trajectory.h"
#include "frontend/feature_velocity.h"
#include "sim/feature_sim.h"

namespace dkvins::test {

// The online-calibration tests' sequence (time offset, rolling shutter; both back-ends): 12 s of
// `easy`, 800 landmarks, 0.5 px noise, seed 5.
inline sim::SimOptions CalibrationSimOptions() {
  sim::SimOptions o;
  o.trajectory = sim::TrajectoryKind::kEasy;
  o.duration_s = 12.0;
  o.num_landmarks = 800;
  o.pixel_noise_sigma = 0.5;
  o.seed = 5;
  o.progress = false;
  return o;
}

// The sliding window's options with its solves bounded by iterations only, as `--deterministic`
// runs are: the default wall-clock budget (max_solver_time_s, for live runs) would make a test's
// result depend on the machine's load.
inline backend::EstimatorOptions IterationBoundedOptions() {
  backend::EstimatorOptions o;
  o.max_solver_time_s = 1e6;
  return o;
}

// Every frame's latest pose, in order.
inline Trajectory RunOnFeatureSequence(const sim::FeatureSequence& s, backend::VioEstimator* e) {
  frontend::FeatureVelocity velocity;
  Trajectory est;
  size_t next_imu = 0;
  for (FeatureFrame f : s.frames) {
    ImuSamples imu;
    while (next_imu < s.imu.size() && s.imu[next_imu].t <= f.t) imu.push_back(s.imu[next_imu++]);
    velocity.Fill(&f);
    e->ProcessFrame(f, imu);
    if (auto p = e->LatestPose()) est.push_back(*p);
  }
  return est;
}

inline Trajectory GroundTruthOf(const sim::FeatureSequence& s) {
  Trajectory gt;
  for (const auto& g : s.gt) gt.push_back({g.t, g.T_W_B});
  return gt;
}

// The fisheye tests' sequence (issue 19; both back-ends): 8 s of `easy` through TUM-VI's 512x512
// equidistant lenses (rays out to ~85 deg), 1000 landmarks, 1 px noise on the raw pixel, seed 1.
inline const sim::FeatureSequence& FisheyeFeatureSequence() {
  static const sim::FeatureSequence s = [] {
    sim::SimOptions o;
    o.trajectory = sim::TrajectoryKind::kEasy;
    o.duration_s = 8.0;
    o.num_landmarks = 1000;
    o.camera = sim::SimCamera::kKannalaBrandt;
    o.pixel_noise_sigma = 1.0;
    o.seed = 1;
    o.progress = false;
    return sim::SimulateFeatures(o);
  }();
  return s;
}

// ATE and resets of an estimator over FisheyeFeatureSequence() (built on its cameras and noise).
struct FisheyeRun {
  double ate_m = 0;
  int resets = 0;
};
inline FisheyeRun RunOnFisheyeSequence(backend::VioEstimator* e) {
  const sim::FeatureSequence& s = FisheyeFeatureSequence();
  const Trajectory est = RunOnFeatureSequence(s, e);
  FisheyeRun r;
  r.ate_m = eval::ComputeAte(est, GroundTruthOf(s), eval::EvalOptions{}).stats.rmse;
  r.resets = e->stats().resets;
  return r;
}

}  // namespace dkvins::test
