// Ceres factor between two consecutive keyframes i and j from IMU preintegration.
//
// Parameter blocks (parameter_blocks.h): pose_i (7), speedbias_i (9), pose_j (7), speedbias_j (9),
// speedbias = [v_W, bg, ba]. Residual (15) = S * [r_p, r_q, r_v, r_bg, r_ba] with the
// unwhitened terms of imu::Preintegration::Evaluate (r_q = Log(dR(bg_i)^T R_i^T R_j)) and
// S the square-root information of the preintegration covariance (S^T S = P^-1).
// Biases enter the preintegrated terms through the first-order correction around the
// preintegration's linearization biases; when the estimate moves beyond the option thresholds
// the owner should call Preintegration::Repropagate between solves (never during one).
// Pose Jacobians: d r / d(tangent) in the first 6 columns, 7th column zero.
#pragma once
#include <memory>

#include <ceres/sized_cost_function.h>

#include "core/measurements.h"
#include "imu/preintegration.h"

namespace dkvins::backend {

class ImuFactor : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  // The factor reads the preintegration at every evaluation (so a Repropagate is seen).
  explicit ImuFactor(std::shared_ptr<const imu::Preintegration> preintegration,
                     const Eigen::Vector3d& gravity_W = GravityW());

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const imu::Preintegration& preintegration() const { return *pre_; }

 private:
  std::shared_ptr<const imu::Preintegration> pre_;
  Eigen::Vector3d g_;
};

}  // namespace dkvins::backend
