// Online calibration pieces of the sliding window (issue 18): the camera-IMU time offset prior,
// the excitation test that releases the extrinsics, and what the run reports about both.
// The td observation model is in reprojection_factors.h (TimedObservation).
#pragma once
#include <string>
#include <utility>
#include <vector>

#include <ceres/sized_cost_function.h>

#include "core/lie.h"
#include "core/time.h"

namespace dkvins::backend {

// Gaussian prior on the time offset block (1 double, seconds): r = (td - td0) / sigma.
class TimeOffsetPriorFactor : public ceres::SizedCostFunction<1, 1> {
 public:
  TimeOffsetPriorFactor(double td0_s, double sigma_s) : td0_(td0_s), w_(1.0 / sigma_s) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = w_ * (parameters[0][0] - td0_);
    if (jacobians && jacobians[0]) jacobians[0][0] = w_;
    return true;
  }

 private:
  double td0_, w_;
};

// How far a window rotates about its second-best excited axis (degrees): the rotation vectors
// phi_k = Log(R_0^T R_k) of every frame relative to the first, their scatter S = mean(phi phi^T),
// and sqrt of S's second-largest eigenvalue (rms rotation about that axis). Rotation about one
// axis only leaves the extrinsic translation along it unobservable (Yang et al., "Degenerate
// motion analysis for aided INS", IROS 2019), so the extrinsics are released only above a bound.
double SecondAxisRotationDeg(const std::vector<Mat3>& R_W_B);

// What a run reports about the online calibration (stats.json "calibration", OUT/calibration.yaml).
struct CalibrationStats {
  bool td_estimated = false;
  double td_s = 0.0;  // current (at the end: final) estimate
  // (keyframe stamp in the IMU clock, td when that keyframe left the window), one per keyframe.
  std::vector<std::pair<Timestamp, double>> td_history;
  bool extrinsics_estimated = false;   // the option
  int solves_extrinsics_released = 0;  // solves with the extrinsics free
  int solves_extrinsics_fixed = 0;     // solves where the motion did not excite them
  std::string extrinsics_status = "fixed (estimate_extrinsics off)";
  std::vector<SE3> T_B_C;              // current (at the end: final) extrinsics per camera
};

}  // namespace dkvins::backend
