// ScaledBlockCost (the td fade of the marginalization prior, issue 18): same residuals, the
// scaled block's Jacobian s times the wrapped cost's numerical derivative, the others unchanged,
// and so the information on the scaled block shrinks by s^2 and its cross terms by s.
#include "backend/scaled_block_cost.h"

#include <cmath>
#include <memory>

#include <ceres/sized_cost_function.h>
#include <gtest/gtest.h>

#include "support/numeric_diff.h"

namespace dkvins::backend {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// r = (sin(x0) * t, x1^2 + t^2, x2 * t): blocks x (3) and t (1), coupled nonlinearly.
class CoupledCost : public ceres::SizedCostFunction<3, 3, 1> {
 public:
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const double* x = p[0];
    const double t = p[1][0];
    r[0] = std::sin(x[0]) * t;
    r[1] = x[1] * x[1] + t * t;
    r[2] = x[2] * t;
    if (J && J[0]) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Jx(J[0]);
      Jx << std::cos(x[0]) * t, 0, 0, 0, 2 * x[1], 0, 0, 0, t;
    }
    if (J && J[1]) J[1][0] = std::sin(x[0]), J[1][1] = 2 * t, J[1][2] = x[2];
    return true;
  }
};

Eigen::VectorXd Residual(const ceres::CostFunction& c, const Eigen::Vector3d& x, double t) {
  const double* p[2] = {x.data(), &t};
  Eigen::VectorXd r(3);
  c.Evaluate(p, r.data(), nullptr);
  return r;
}

TEST(ScaledBlockCost, ScalesOnlyTheChosenBlocksJacobianAndKeepsTheResiduals) {
  const auto inner = std::make_shared<CoupledCost>();
  const double s = std::sqrt(0.9);
  const ScaledBlockCost scaled(inner, 1, s);
  ASSERT_EQ(scaled.num_residuals(), 3);
  ASSERT_EQ(scaled.parameter_block_sizes(), inner->parameter_block_sizes());
  const Eigen::Vector3d x(0.3, -1.2, 0.7);
  const double t = 0.02;
  const double* p[2] = {x.data(), &t};
  Eigen::Vector3d r;
  RowMatrix Jx(3, 3), Jt(3, 1);
  double* J[2] = {Jx.data(), Jt.data()};
  ASSERT_TRUE(scaled.Evaluate(p, r.data(), J));
  EXPECT_TRUE(r.isApprox(Residual(*inner, x, t), 1e-15));
  const Eigen::MatrixXd nx = test::NumericJacobian([&](const Eigen::VectorXd& d) { return Residual(*inner, x + d, t); }, 3);
  const Eigen::MatrixXd nt = test::NumericJacobian([&](const Eigen::VectorXd& d) { return Residual(*inner, x, t + d(0)); }, 1);
  EXPECT_LT((Jx - nx).norm(), 1e-8);
  EXPECT_LT((Jt - s * nt).norm(), 1e-8);
  // Information J^T J: the t entry times s^2, the x-t cross terms times s, x-x unchanged.
  const Eigen::MatrixXd Jn = (Eigen::MatrixXd(3, 4) << nx, nt).finished();
  const Eigen::MatrixXd Js = (Eigen::MatrixXd(3, 4) << Jx, Jt).finished();
  const Eigen::MatrixXd In = Jn.transpose() * Jn, Is = Js.transpose() * Js;
  EXPECT_NEAR(Is(3, 3), s * s * In(3, 3), 1e-8);
  EXPECT_LT((Is.topRightCorner(3, 1) - s * In.topRightCorner(3, 1)).norm(), 1e-8);
  EXPECT_LT((Is.topLeftCorner(3, 3) - In.topLeftCorner(3, 3)).norm(), 1e-8);
}

TEST(ScaledBlockCost, LeavesAnUnrequestedJacobianAlone) {
  const ScaledBlockCost scaled(std::make_shared<CoupledCost>(), 1, 0.5);
  const Eigen::Vector3d x(0.1, 0.2, 0.3);
  const double t = 0.5;
  const double* p[2] = {x.data(), &t};
  Eigen::Vector3d r;
  RowMatrix Jx(3, 3);
  double* J[2] = {Jx.data(), nullptr};  // td's Jacobian not asked for: nothing to scale
  ASSERT_TRUE(scaled.Evaluate(p, r.data(), J));
  EXPECT_NEAR(Jx(0, 0), std::cos(0.1) * 0.5, 1e-15);
}

}  // namespace
}  // namespace dkvins::backend
