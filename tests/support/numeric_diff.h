// Central-difference Jacobians for checking analytic ones.
#pragma once
#include <Eigen/Core>
#include <functional>

namespace dkvins::test {

// J(i, j) = d f_i / d x_j at x, where x lives in a vector space (or a local chart:
// f takes the perturbation delta and returns the residual at x [+] delta).
inline Eigen::MatrixXd NumericJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                       int input_dim, double eps = 1e-6) {
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(input_dim);
  const Eigen::VectorXd f0 = f(zero);
  Eigen::MatrixXd J(f0.size(), input_dim);
  for (int j = 0; j < input_dim; ++j) {
    Eigen::VectorXd d = zero;
    d(j) = eps;
    const Eigen::VectorXd fp = f(d);
    d(j) = -eps;
    const Eigen::VectorXd fm = f(d);
    J.col(j) = (fp - fm) / (2 * eps);
  }
  return J;
}

}  // namespace dkvins::test
