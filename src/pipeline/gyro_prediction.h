// Camera rotation between two frames from the gyro, as the tracker's hint
// (Tracker::SetPredictedRotation): integrating the body rate over the frame interval gives
// R_Bkm1_Bk, and the camera-in-body rotation turns it into R_Ck_Ckm1 = R_C_B R_Bkm1_Bk^T R_B_C.
// The gyro bias is not subtracted (the front-end thread does not see the estimator's): a bias of
// 0.01 rad/s moves a prediction by 0.5 mrad (~0.2 px) at 20 Hz, well inside the LK window.
#pragma once
#include <optional>

#include "core/lie.h"
#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::pipeline {

// R_Bkm1_Bk over [t0, t1] from gyro samples (time order; any span). The rate is interpolated
// linearly between samples and held constant before the first and after the last one.
// nullopt when there is no sample or t1 <= t0.
std::optional<Mat3> IntegrateGyro(const ImuSamples& imu, Timestamp t0, Timestamp t1);

// Keeps the gyro samples since the last tracked frame and predicts the camera rotation from that
// frame to the next one.
class GyroRotationPredictor {
 public:
  explicit GyroRotationPredictor(const SE3& T_B_C) : R_B_C_(T_B_C.R()) {}
  // Appends samples (time order, as the frame source delivers them, skipped frames included).
  void AddImu(const ImuSamples& imu);
  // R_Ck_Ckm1 from the last frame passed to FrameTracked to t; nullopt for the first frame or
  // when no gyro sample is there.
  std::optional<Mat3> Predict(Timestamp t) const;
  // t becomes the reference frame; samples no longer needed are dropped.
  void FrameTracked(Timestamp t);
  // Forgets the reference frame (the next Predict gives nullopt).
  void Reset() { last_frame_.reset(); }

 private:
  Mat3 R_B_C_;
  ImuSamples imu_;
  std::optional<Timestamp> last_frame_;
};

}  // namespace dkvins::pipeline
