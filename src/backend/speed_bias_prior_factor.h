// Gaussian prior on a speed-bias block [v, bg, ba] around a given value with per-part sigmas.
// Used once at initialization: biases start near zero (or the static gyro estimate), which
// keeps them from absorbing gravity and motion while the window holds few frames.
#pragma once
#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

namespace dkvins::backend {

class SpeedBiasPriorFactor : public ceres::SizedCostFunction<9, 9> {
 public:
  SpeedBiasPriorFactor(const Eigen::Matrix<double, 9, 1>& mean, double sigma_v, double sigma_bg, double sigma_ba)
      : mean_(mean) {
    w_ << Eigen::Vector3d::Constant(1.0 / sigma_v), Eigen::Vector3d::Constant(1.0 / sigma_bg),
        Eigen::Vector3d::Constant(1.0 / sigma_ba);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Map<const Eigen::Matrix<double, 9, 1>> x(parameters[0]);
    Eigen::Map<Eigen::Matrix<double, 9, 1>> r(residuals);
    r = w_.cwiseProduct(x - mean_);
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>> J(jacobians[0]);
      J = w_.asDiagonal();
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 9, 1> mean_, w_;
};

}  // namespace dkvins::backend
