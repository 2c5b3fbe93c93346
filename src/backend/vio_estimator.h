// What the pipeline needs from a visual-inertial back-end: the sliding window (backend::Estimator)
// and the MSCKF filter (filter::Msckf) both implement it.
#pragma once
#include <optional>
#include <vector>

#include "core/feature_frame.h"
#include "core/keyframe.h"
#include "core/measurements.h"
#include "core/trajectory.h"
#include "backend/state_covariance.h"
#include "imu/nav_state.h"

namespace dkvins::backend {

struct EstimatorStats;

class VioEstimator {
 public:
  virtual ~VioEstimator() = default;
  // imu: raw samples up to the frame's time (any overlap with earlier calls is ignored).
  virtual void ProcessFrame(const FeatureFrame& frame, const ImuSamples& imu) = 0;
  // Latest estimate of the newest frame; nullopt before initialization.
  virtual std::optional<StampedPose> LatestPose() const = 0;
  virtual std::optional<imu::NavState> LatestState() const = 0;
  // Keyframes whose poses became final (left the window) since the last call.
  virtual std::vector<StampedPose> TakeFinishedKeyframes() = 0;
  // Keyframes still in the window (for flushing at the end of a run).
  virtual std::vector<StampedPose> WindowKeyframes() const = 0;
  virtual const EstimatorStats& stats() const = 0;
  // Stamp in the IMU clock that the outputs (poses, keyframes) give the frame taken at camera
  // time t_cam: t_cam + the camera-IMU time offset (the same time when no offset is estimated).
  virtual Timestamp ImuClockStamp(Timestamp t_cam) const { return t_cam; }
  // Keyframe data for loop closure (off by default).
  virtual void EnableKeyframeData(bool on) = 0;
  virtual std::vector<KeyframeData> TakeFinishedKeyframeData() = 0;
  virtual std::vector<KeyframeData> WindowKeyframeData() const = 0;
  // Covariance of the newest state (state_covariance.h) for OUT/state.csv: off by default (the
  // sliding window computes it after each solve only when on); nullopt when off, before
  // initialization, or when it could not be computed for the newest frame.
  virtual void EnableStateCovariance(bool /*on*/) {}
  virtual std::optional<Mat15> LatestStateCovariance() const { return std::nullopt; }
};

}  // namespace dkvins::backend
