// Feeding the MSCKF a feature-level simulation (known ground truth): shared by the filter's
// unit tests (msckf_test.cpp) and its Monte-Carlo consistency run (msckf_consistency_test.cpp).
#pragma once
#include "backend/vio_estimator.h"
#include "core/trajectory.h"
#include "sim/feature_sim.h"

namespace dkvins::filter::test {

inline sim::FeatureSequence Simulate(sim::TrajectoryKind kind, double duration_s, double static_s, std::uint32_t seed,
                              double pixel_noise = 0.5) {
  sim::SimOptions o;
  o.trajectory = kind;
  o.duration_s = duration_s;
  o.static_s = static_s;
  o.num_landmarks = 800;
  o.pixel_noise_sigma = pixel_noise;
  o.seed = seed;
  o.progress = false;
  return sim::SimulateFeatures(o);
}

// IMU samples in (t0, t1].
inline ImuSamples ImuBetween(const ImuSamples& imu, Timestamp t0, Timestamp t1) {
  ImuSamples out;
  for (const auto& m : imu)
    if (m.t > t0 && m.t <= t1) out.push_back(m);
  return out;
}

// Feeds frames [first, end) (end -1: all) with the IMU since the previous frame.
inline void Feed(backend::VioEstimator& e, const sim::FeatureSequence& s, int first, int end, Trajectory* out = nullptr) {
  if (end < 0) end = static_cast<int>(s.frames.size());
  Timestamp prev = first == 0 ? s.imu.front().t - 1 : s.frames[first - 1].t;
  for (int i = first; i < end; ++i) {
    e.ProcessFrame(s.frames[i], ImuBetween(s.imu, prev, s.frames[i].t));
    prev = s.frames[i].t;
    if (out)
      if (auto p = e.LatestPose()) out->push_back(*p);
  }
}

inline backend::EstimatorOptions MsckfType(backend::SensorMode mode) {
  backend::EstimatorOptions o;
  o.type = backend::kMsckfType;
  o.mode = mode;
  return o;
}

}  // namespace dkvins::filter::test
