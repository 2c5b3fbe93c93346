// A cost function with one parameter block's Jacobian scaled by s. To a linearization of it (a
// marginalization prior) a step d of that block looks like s * d: the information on the block
// shrinks by s^2 while its correlation coefficients with the other blocks stay. Applied to the
// prior at every marginalization it is a fading memory of that one block (the time offset td,
// estimator_marginalize.cpp); the residual values are unchanged.
#pragma once
#include <memory>
#include <utility>

#include <ceres/cost_function.h>

namespace dkvins::backend {

class ScaledBlockCost : public ceres::CostFunction {
 public:
  ScaledBlockCost(std::shared_ptr<const ceres::CostFunction> cost, int scaled_block, double s)
      : cost_(std::move(cost)), block_(scaled_block), s_(s) {
    set_num_residuals(cost_->num_residuals());
    *mutable_parameter_block_sizes() = cost_->parameter_block_sizes();
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!cost_->Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians && jacobians[block_])
      for (int i = 0; i < num_residuals() * parameter_block_sizes()[block_]; ++i) jacobians[block_][i] *= s_;
    return true;
  }

 private:
  std::shared_ptr<const ceres::CostFunction> cost_;
  int block_;
  double s_;
};

}  // namespace dkvins::backend
