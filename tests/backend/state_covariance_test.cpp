// backend/state_covariance.h: the newest frame's covariance by Schur complement of the points
// (window_solver.h: MarginalCovariance),
// cross-checked against the inverse of Ceres' full J^T J on a small problem with the window's block
// layout: two poses (PoseManifold), two speed-bias blocks, inverse-depth-like scalars coupled to
// the poses under a Cauchy loss, priors, and a constant block.
#include <cmath>
#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "backend/parameter_blocks.h"
#include "core/pose_manifold.h"
#include "backend/pose_prior_factor.h"
#include "backend/speed_bias_prior_factor.h"
#include "backend/state_covariance.h"

namespace dkvins::backend {
namespace {

// r = A p_a + B p_b + c rho - z: a point (scalar rho) seen from the positions of two poses; the
// pose Jacobians fill the position columns (tangent = ambient there), 7th column zero.
class PointFactor : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  PointFactor(const Eigen::Matrix<double, 2, 3>& A, const Eigen::Matrix<double, 2, 3>& B, const Vec2& c)
      : A_(A), B_(B), c_(c) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    Eigen::Map<Vec2> res(r);
    res = A_ * Eigen::Map<const Vec3>(x[0]) + B_ * Eigen::Map<const Vec3>(x[1]) + c_ * x[2][0] - Vec2(0.1, -0.2);
    if (J) {
      for (int k = 0; k < 2; ++k)
        if (J[k]) {
          Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> j(J[k]);
          j.setZero();
          j.leftCols<3>() = k == 0 ? A_ : B_;
        }
      if (J[2]) {
        Eigen::Map<Vec2> jr(J[2]);
        jr = c_;
      }
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 2, 3> A_, B_;
  Vec2 c_;
};

// r = v_b - v_a - (p_b - p_a) / dt: ties the velocities of two speed-bias blocks to the positions.
class MotionFactor : public ceres::SizedCostFunction<3, 7, 9, 7, 9> {
 public:
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    Eigen::Map<Vec3> res(r);
    res = Eigen::Map<const Vec3>(x[3]) - Eigen::Map<const Vec3>(x[1]) -
          (Eigen::Map<const Vec3>(x[2]) - Eigen::Map<const Vec3>(x[0])) / 0.1;
    if (J) {
      const double s[4] = {10.0, -1.0, -10.0, 1.0};
      const int cols[4] = {7, 9, 7, 9};
      for (int k = 0; k < 4; ++k)
        if (J[k]) {
          Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(J[k], 3, cols[k]);
          j.setZero();
          j.leftCols<3>() = s[k] * Mat3::Identity();
        }
    }
    return true;
  }
};

struct ToyWindow {
  double pose[2][7], sb[2][9], ext[7];
  std::vector<double> depths;
  PoseManifold manifold;
  ceres::Problem problem;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  ceres::CauchyLoss loss{1.0};
  std::vector<ResidualTerm> terms;  // the same residuals for FrameCovariance (not owning)

  ToyWindow() : problem(Options()) {
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int f = 0; f < 2; ++f) {
      PoseToBlock(SE3(Quat(Eigen::AngleAxisd(0.3 * f + 0.1, Vec3(1, 2, 3).normalized())), Vec3(f, 0.5, -0.2)), pose[f]);
      for (double& v : sb[f]) v = 0.1 * n(rng);
      problem.AddParameterBlock(pose[f], 7, &manifold);
      problem.AddParameterBlock(sb[f], 9);
    }
    PoseToBlock(SE3(), ext);
    problem.AddParameterBlock(ext, 7, &manifold);
    problem.SetParameterBlockConstant(ext);
    depths.resize(40);
    for (double& d : depths) d = 0.5 + 0.1 * n(rng);
    Add(new PosePriorFactor(PoseFromBlock(pose[0]), 0.01, 0.05, 0.02), nullptr, {pose[0]});
    Eigen::Matrix<double, 9, 1> sb0 = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(sb[0]);
    Add(new SpeedBiasPriorFactor(sb0, 0.1, 0.01, 0.1), nullptr, {sb[0]});
    Add(new SpeedBiasPriorFactor(sb0, 0.5, 0.02, 0.3), nullptr, {sb[1]});
    Add(new PosePriorFactor(PoseFromBlock(pose[1]), 0.5, 0.1, 0.3), nullptr, {pose[1]});
    Add(new MotionFactor, nullptr, {pose[0], sb[0], pose[1], sb[1]});
    for (double& d : depths) {
      Eigen::Matrix<double, 2, 3> A, B;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) A(i, j) = n(rng), B(i, j) = n(rng);
      Add(new PointFactor(A, B, Vec2(n(rng), n(rng))), &loss, {pose[0], pose[1], &d});
    }
  }
  static ceres::Problem::Options Options() {
    ceres::Problem::Options o;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }
  void Add(ceres::CostFunction* c, ceres::LossFunction* l, std::vector<double*> blocks) {
    costs.emplace_back(c);
    problem.AddResidualBlock(c, l, blocks);
    terms.push_back({std::shared_ptr<const ceres::CostFunction>(std::shared_ptr<void>(), c),
                     std::shared_ptr<const ceres::LossFunction>(std::shared_ptr<void>(), l), blocks});
  }
  // States 0..3: pose 0, speed-bias 0, pose 1, speed-bias 1; 4: the constant extrinsic.
  std::vector<SolverState> States() {
    return {{pose[0], 7, true, false}, {sb[0], 9, false, false}, {pose[1], 7, true, false},
            {sb[1], 9, false, false}, {ext, 7, true, true}};
  }
};

// The reference: Ceres' Jacobian of the whole problem (its loss correction and manifolds; every
// free block, the points included), J^T J inverted densely, the frame's block read off. (Not
// ceres::Covariance: its dense SVD path mixes Eigen allocators across the static Ceres library
// and this binary, which AddressSanitizer reports as a bad free.)
Mat15 CeresCovariance(ToyWindow& w, int frame) {
  ceres::Problem::EvaluateOptions o;
  o.parameter_blocks = {w.pose[0], w.sb[0], w.pose[1], w.sb[1]};
  for (double& d : w.depths) o.parameter_blocks.push_back(&d);
  ceres::CRSMatrix crs;
  EXPECT_TRUE(w.problem.Evaluate(o, nullptr, nullptr, nullptr, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  const Eigen::MatrixXd C = (J.transpose() * J).inverse();
  const int off = frame * 15;  // pose (6) then speed-bias (9) of each frame, in that order
  return C.block<15, 15>(off, off);
}

TEST(StateCovariance, SchurComplementAgreesWithCeresCovariance) {
  ToyWindow w;
  for (int frame = 0; frame < 2; ++frame) {
    const auto P = FrameCovariance(w.States(), w.terms, 2 * frame, 2 * frame + 1);
    ASSERT_TRUE(P.has_value());
    const Mat15 ref = CeresCovariance(w, frame);
    EXPECT_LT((*P - ref).cwiseAbs().maxCoeff(), 1e-9 * ref.cwiseAbs().maxCoeff()) << "frame " << frame;
    EXPECT_LT((*P - P->transpose()).cwiseAbs().maxCoeff(), 1e-15 * P->cwiseAbs().maxCoeff());
  }
}

TEST(StateCovariance, WithoutSpeedBiasTheImuRowsAreNaN) {
  ToyWindow w;
  const auto P = FrameCovariance(w.States(), w.terms, 2, -1);
  ASSERT_TRUE(P.has_value());
  const Vec15 s = StdDevOf(*P);
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(std::isfinite(s(k)) && s(k) > 0) << k;
  for (int k = 6; k < 15; ++k) EXPECT_TRUE(std::isnan(s(k))) << k;
  const Mat15 ref = CeresCovariance(w, 1);
  EXPECT_LT((P->topLeftCorner<6, 6>() - ref.topLeftCorner<6, 6>()).cwiseAbs().maxCoeff(), 1e-9 * ref.cwiseAbs().maxCoeff());
}

TEST(StateCovariance, UnconstrainedStateGivesNoCovariance) {
  ToyWindow w;
  double free_block[3] = {0, 0, 0};  // a state in no residual: singular information
  std::vector<SolverState> states = w.States();
  states.push_back({free_block, 3, false, false});
  EXPECT_FALSE(FrameCovariance(states, w.terms, 2, 3).has_value());
}

// r = a - b over two scalars: they are no longer independent points.
class PairFactor : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    r[0] = x[0][0] - x[1][0];
    if (J && J[0]) J[0][0] = 1.0;
    if (J && J[1]) J[1][0] = -1.0;
    return true;
  }
};

TEST(StateCovariance, ResidualCouplingTwoPointsIsRefused) {
  ToyWindow w;
  w.Add(new PairFactor, nullptr, {&w.depths[0], &w.depths[1]});
  EXPECT_FALSE(FrameCovariance(w.States(), w.terms, 2, 3).has_value());
}

TEST(StateCovariance, ResidualOnABlockThatIsNeitherStateNorPointIsRefused) {
  ToyWindow w;
  std::vector<SolverState> states = w.States();
  states.erase(states.begin() + 1);  // speed-bias 0 (9 doubles) is no longer a state
  EXPECT_FALSE(FrameCovariance(states, w.terms, 1, 2).has_value());
}

TEST(StateCovariance, StdDevOfNegativeVarianceIsNaN) {
  Mat15 P = Mat15::Identity() * 4.0;
  P(3, 3) = -1.0;
  const Vec15 s = StdDevOf(P);
  EXPECT_DOUBLE_EQ(s(0), 2.0);
  EXPECT_TRUE(std::isnan(s(3)));
}

}  // namespace
}  // namespace dkvins::backend
