// One residual block of the back end: a cost function over parameter blocks (by address), with
// an optional robust loss. What the estimator builds each solve and hands to the solver and to
// the marginalization.
#pragma once
#include <memory>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

namespace dkvins::backend {

struct ResidualTerm {
  std::shared_ptr<const ceres::CostFunction> cost;
  std::shared_ptr<const ceres::LossFunction> loss;  // null: squared loss
  std::vector<double*> blocks;
};

}  // namespace dkvins::backend
