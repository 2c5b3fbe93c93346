#include "backend/window_solver.h"

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "backend/marginalization.h"
#include "backend/parameter_blocks.h"
#include "core/pose_manifold.h"
#include "backend/pose_prior_factor.h"
#include "backend/reprojection_factors.h"
#include "core/error.h"
#include "core/lie.h"

namespace dkvins::backend {
namespace {

// r = A x - z on one Euclidean block (a speed-bias-like state with a prior).
class EuclideanPrior : public ceres::CostFunction {
 public:
  EuclideanPrior(Eigen::MatrixXd A, Eigen::VectorXd z) : A_(std::move(A)), z_(std::move(z)) {
    mutable_parameter_block_sizes()->push_back(static_cast<int>(A_.cols()));
    set_num_residuals(static_cast<int>(A_.rows()));
  }
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> x(p[0], A_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, A_.rows()) = A_ * x - z_;
    if (jacobians && jacobians[0])
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], A_.rows(),
                                                                                          A_.cols()) = A_;
    return true;
  }

 private:
  Eigen::MatrixXd A_;
  Eigen::VectorXd z_;
};

constexpr double kSqrtInfo = 460.0 / 1.5;

// A small window: 5 body poses looking at 40 points (inverse depths anchored in their first
// frame), a stereo pair, a pose prior on frame 0 (the gauge), a 9-vector state with a prior, a
// few gross outliers under a Cauchy loss. Truth and a perturbed start.
struct WindowProblem {
  std::vector<SE3> truth;
  std::vector<std::array<double, 7>> pose;
  std::array<double, 7> ext0{}, ext1{};
  std::vector<double> inv_depth, inv_depth_true;
  std::array<double, 9> sb{};
  std::vector<ResidualTerm> residuals;

  explicit WindowProblem(unsigned seed, int outliers = 3) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    const SE3 T_B_C0(so3::Exp(Vec3(0.0, 0.0, 0.0)), Vec3(0.0, 0.0, 0.0));
    const SE3 T_B_C1(so3::Exp(Vec3(0.0, 0.01, 0.0)), Vec3(0.11, 0.0, 0.0));
    PoseToBlock(T_B_C0, ext0.data());
    PoseToBlock(T_B_C1, ext1.data());
    for (int i = 0; i < 5; ++i) {
      truth.push_back(SE3(so3::Exp(Vec3(0.02 * i, -0.03 * i, 0.05 * i)), Vec3(0.15 * i, 0.05 * i, 0.02 * i)));
      std::array<double, 7> b{};
      const SE3 start = i == 0 ? truth[i] : truth[i].Plus((Vec6() << 0.02 * n(rng), 0.02 * n(rng), 0.02 * n(rng),
                                                          0.01 * n(rng), 0.01 * n(rng), 0.01 * n(rng))
                                                             .finished());
      PoseToBlock(start, b.data());
      pose.push_back(b);
    }
    auto loss = std::make_shared<ceres::CauchyLoss>(1.0);
    residuals.push_back({std::make_shared<PosePriorFactor>(truth[0], 0.01, 0.01, 0.01), nullptr, {pose[0].data()}});
    const int num_points = 40;
    inv_depth.resize(num_points);
    inv_depth_true.resize(num_points);
    std::uniform_real_distribution<double> u(-0.6, 0.6), depth(2.0, 6.0);
    int outliers_left = outliers;
    for (int k = 0; k < num_points; ++k) {
      const int anchor = k % 2;
      const Vec2 xy_a(u(rng), u(rng));
      const double d = depth(rng);
      inv_depth_true[k] = 1.0 / d;
      inv_depth[k] = inv_depth_true[k] * (1.0 + 0.2 * n(rng));
      const Vec3 p_W = truth[anchor] * (T_B_C0 * Vec3(xy_a.x() * d, xy_a.y() * d, d));
      auto observe = [&](int frame, const SE3& T_B_C) {
        const Vec3 p_C = (truth[frame] * T_B_C).Inverse() * p_W;
        return Vec2(p_C.x() / p_C.z(), p_C.y() / p_C.z());
      };
      residuals.push_back({std::make_shared<ProjectionOneFrameTwoCamFactor>(xy_a, observe(anchor, T_B_C1), kSqrtInfo),
                           loss, {ext0.data(), ext1.data(), &inv_depth[k]}});
      for (int j = anchor + 1; j < 5; ++j) {
        Vec2 xy_j = observe(j, T_B_C0);
        if (outliers_left > 0 && j == 4) xy_j += Vec2(0.05, -0.04), --outliers_left;  // ~15 px off
        residuals.push_back({std::make_shared<ProjectionTwoFrameOneCamFactor>(xy_a, xy_j, kSqrtInfo), loss,
                             {pose[anchor].data(), pose[j].data(), ext0.data(), &inv_depth[k]}});
      }
    }
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(9, 9) * 10.0;
    A(0, 1) = 3.0;
    Eigen::VectorXd z(9);
    for (int i = 0; i < 9; ++i) z(i) = n(rng);
    residuals.push_back({std::make_shared<EuclideanPrior>(A, z), nullptr, {sb.data()}});
  }

  std::vector<SolverState> States() {
    std::vector<SolverState> s;
    for (auto& p : pose) s.push_back({p.data(), kPoseSize, true, false});
    s.push_back({sb.data(), kSpeedBiasSize, false, false});
    s.push_back({ext0.data(), kPoseSize, true, true});
    s.push_back({ext1.data(), kPoseSize, true, true});
    return s;
  }

  // The same residuals solved by Ceres to convergence (the reference).
  void SolveWithCeres() {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    static PoseManifold manifold;
    for (const SolverState& st : States()) {
      problem.AddParameterBlock(st.x, st.size, st.pose ? &manifold : nullptr);
      if (st.constant) problem.SetParameterBlockConstant(st.x);
    }
    for (const ResidualTerm& r : residuals)
      problem.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost.get()),
                               const_cast<ceres::LossFunction*>(r.loss.get()), r.blocks);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  }

  double Cost() const {
    double c = 0.0;
    for (const ResidualTerm& r : residuals) {
      Eigen::VectorXd res(r.cost->num_residuals());
      r.cost->Evaluate(r.blocks.data(), res.data(), nullptr);
      double rho[3] = {res.squaredNorm(), 1, 0};
      if (r.loss) r.loss->Evaluate(res.squaredNorm(), rho);
      c += 0.5 * rho[0];
    }
    return c;
  }
};

WindowSolverOptions Tight() {
  WindowSolverOptions o;
  o.max_iterations = 100;
  o.function_tolerance = 1e-14;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  return o;
}

TEST(WindowSolver, ReachesTheMinimumCeresFindsOnAWindowWithOutliers) {
  for (unsigned seed : {1u, 2u, 3u}) {
    WindowProblem ours(seed), ref(seed);
    const double start_cost = ours.Cost();
    const WindowSolverSummary s = SolveWindow(ours.States(), ours.residuals, Tight());
    ref.SolveWithCeres();
    ASSERT_TRUE(s.usable);
    EXPECT_NEAR(s.initial_cost, start_cost, 1e-9 * start_cost);
    EXPECT_NEAR(s.final_cost, ours.Cost(), 1e-9 * start_cost) << "the summary's cost is the cost of the values left";
    EXPECT_LT(s.final_cost, 0.05 * start_cost) << "seed " << seed << ": what is left is the outliers' (Cauchy) cost";
    EXPECT_NEAR(s.final_cost, ref.Cost(), 1e-6 * ref.Cost() + 1e-9) << "seed " << seed;
    for (size_t i = 0; i < ours.pose.size(); ++i) {
      const Vec6 d = PoseFromBlock(ours.pose[i].data()).Minus(PoseFromBlock(ref.pose[i].data()));
      EXPECT_LT(d.norm(), 1e-6) << "seed " << seed << " pose " << i;
    }
    for (size_t k = 0; k < ours.inv_depth.size(); ++k) EXPECT_NEAR(ours.inv_depth[k], ref.inv_depth[k], 1e-6);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(ours.sb[i], ref.sb[i], 1e-9);
  }
}

TEST(WindowSolver, RecoversTheTruthOfANoiseFreeWindow) {
  WindowProblem p(4, /*outliers=*/0);
  SolveWindow(p.States(), p.residuals, Tight());
  for (size_t i = 0; i < p.pose.size(); ++i)
    EXPECT_LT(PoseFromBlock(p.pose[i].data()).Minus(p.truth[i]).norm(), 1e-7) << "pose " << i;
  for (size_t k = 0; k < p.inv_depth.size(); ++k) EXPECT_NEAR(p.inv_depth[k], p.inv_depth_true[k], 1e-7);
}

TEST(WindowSolver, LeavesConstantStatesUntouched) {
  WindowProblem p(5);
  const auto ext0 = p.ext0;
  std::vector<SolverState> states = p.States();
  states[2].constant = true;  // pose 2 held
  const auto pose2 = p.pose[2];
  SolveWindow(states, p.residuals, Tight());
  EXPECT_EQ(p.ext0, ext0);
  EXPECT_EQ(p.pose[2], pose2);
  EXPECT_NE(p.pose[3], WindowProblem(5).pose[3]) << "the free states moved";
}

TEST(WindowSolver, StopsAtTheIterationBudget) {
  WindowProblem p(6);
  WindowSolverOptions o = Tight();
  o.max_iterations = 2;
  const WindowSolverSummary s = SolveWindow(p.States(), p.residuals, o);
  EXPECT_LE(s.iterations, 2);
  EXPECT_LE(s.accepted_steps, 2);
  EXPECT_LT(s.final_cost, s.initial_cost);
}

TEST(WindowSolver, IsDeterministic) {
  WindowProblem a(7), b(7);
  SolveWindow(a.States(), a.residuals, WindowSolverOptions{});
  SolveWindow(b.States(), b.residuals, WindowSolverOptions{});
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.inv_depth, b.inv_depth);
}

TEST(WindowSolver, ANonFiniteStartIsReportedAndNothingMoves) {
  WindowProblem p(8);
  p.sb[0] = std::nan("");  // its prior's residual is NaN
  const auto pose = p.pose;
  const WindowSolverSummary s = SolveWindow(p.States(), p.residuals, Tight());
  EXPECT_FALSE(s.usable);
  EXPECT_EQ(p.pose, pose);
}

TEST(WindowSolver, RejectsResidualsItCannotEliminate) {
  WindowProblem p(9);
  std::array<double, 7> stranger{0, 0, 0, 0, 0, 0, 1};
  std::vector<ResidualTerm> bad = p.residuals;
  bad.push_back({std::make_shared<ProjectionTwoFrameOneCamFactor>(Vec2(0.1, 0.1), Vec2(0.1, 0.1), kSqrtInfo), nullptr,
                 {p.pose[0].data(), stranger.data(), p.ext0.data(), &p.inv_depth[0]}});
  EXPECT_THROW(SolveWindow(p.States(), bad, Tight()), Error) << "a size-7 block that is not a state";
  std::vector<ResidualTerm> two = p.residuals;
  two.push_back({std::make_shared<ProjectionTwoFrameOneCamTdFactor>(TimedObservation{}, TimedObservation{}, kSqrtInfo),
                 nullptr, {p.pose[0].data(), p.pose[1].data(), p.ext0.data(), &p.inv_depth[0], &p.inv_depth[1]}});
  EXPECT_THROW(SolveWindow(p.States(), two, Tight()), Error) << "one residual on two eliminated blocks";
}

// The prior's own linearization (from its stored J^T J) agrees with J^T J and J^T r of Evaluate.
TEST(WindowSolver, MarginalizationPriorLinearizationMatchesItsJacobians) {
  WindowProblem p(10);
  MarginalizationInfo info;  // frame 0 and the points anchored in it (the even ones) dropped
  auto anchored_in_0 = [&](const double* b) {
    const auto k = b - p.inv_depth.data();
    return k >= 0 && k < static_cast<long>(p.inv_depth.size()) && k % 2 == 0;
  };
  for (const ResidualTerm& r : p.residuals) {
    std::vector<int> drop;
    for (size_t j = 0; j < r.blocks.size(); ++j)
      if (r.blocks[j] == p.pose[0].data() || anchored_in_0(r.blocks[j])) drop.push_back(static_cast<int>(j));
    if (!drop.empty()) info.AddResidualBlock(r.cost, r.loss, r.blocks, drop);
  }
  const auto prior = info.Marginalize();
  MarginalizationFactor factor(prior);
  // Move the kept blocks away from the linearization point: the pose Jacobian correction matters.
  for (size_t i = 1; i < p.pose.size(); ++i)
    PoseToBlock(PoseFromBlock(p.pose[i].data()).Plus((Vec6() << 0.01, -0.02, 0.01, 0.05, -0.04, 0.03).finished()),
                p.pose[i].data());
  const std::vector<double*>& blocks = prior->parameter_blocks();
  const int n = prior->tangent_dim();
  Eigen::VectorXd r(n);
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(blocks.size());
  std::vector<double*> jp;
  for (size_t k = 0; k < blocks.size(); ++k) {
    J[k].resize(n, prior->block_sizes()[k]);
    jp.push_back(J[k].data());
  }
  ASSERT_TRUE(factor.Evaluate(blocks.data(), r.data(), jp.data()));
  Eigen::MatrixXd Jt(n, n);
  for (size_t k = 0; k < blocks.size(); ++k)
    Jt.middleCols(prior->tangent_offsets()[k], prior->tangent_sizes()[k]) = J[k].leftCols(prior->tangent_sizes()[k]);
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  const double cost = factor.Linearize(blocks.data(), &H, &g);
  EXPECT_NEAR(cost, 0.5 * r.squaredNorm(), 1e-9 * (1.0 + cost));
  const Eigen::MatrixXd H_ref = Jt.transpose() * Jt;
  EXPECT_LT((H - H_ref).norm(), 1e-9 * H_ref.norm());
  EXPECT_LT((g - Jt.transpose() * r).norm(), 1e-9 * (1.0 + g.norm()));
}

// The prior from the window solver's linearization (the default) and from the dense reference
// linearization are the same: frame 0 with the points anchored in it (Cauchy loss active on the
// outliers), then frame 1 with its points and that first prior, away from its linearization point.
TEST(WindowSolver, MarginalizationFromItsLinearizationEqualsTheDensePrior) {
  WindowProblem p(11);
  SolveWindow(p.States(), p.residuals, WindowSolverOptions{});
  auto collect = [&](int frame, const std::shared_ptr<MarginalizationPrior>& previous) {
    MarginalizationInfo info;
    auto dropped = [&](const double* b) {
      const auto k = b - p.inv_depth.data();
      return b == p.pose[frame].data() ||
             (k >= 0 && k < static_cast<long>(p.inv_depth.size()) && k % 2 == frame);
    };
    for (const ResidualTerm& r : p.residuals) {
      std::vector<int> drop;
      for (size_t j = 0; j < r.blocks.size(); ++j)
        if (dropped(r.blocks[j])) drop.push_back(static_cast<int>(j));
      const bool touches_sb = r.blocks.size() == 1 && r.blocks[0] == p.sb.data();  // a 9-row term on a kept state
      if (!drop.empty() || (frame == 0 && touches_sb)) info.AddResidualBlock(r.cost, r.loss, r.blocks, drop);
    }
    if (previous) {
      std::vector<int> drop;
      for (size_t j = 0; j < previous->parameter_blocks().size(); ++j)
        if (previous->parameter_blocks()[j] == p.pose[frame].data()) drop.push_back(static_cast<int>(j));
      info.AddResidualBlock(std::make_shared<MarginalizationFactor>(previous), nullptr, previous->parameter_blocks(),
                            drop);
    }
    return info;
  };
  auto expect_same = [](const MarginalizationPrior& fast, const MarginalizationPrior& dense, const char* what) {
    ASSERT_EQ(fast.parameter_blocks(), dense.parameter_blocks()) << what;
    EXPECT_EQ(fast.rank(), dense.rank()) << what;
    EXPECT_LT((fast.Information() - dense.Information()).norm(), 1e-9 * dense.Information().norm()) << what;
    const Eigen::VectorXd b_fast = fast.jacobian().transpose() * fast.residual();  // -b*
    const Eigen::VectorXd b_dense = dense.jacobian().transpose() * dense.residual();
    EXPECT_GT(b_dense.norm(), 0.0) << what << ": outliers leave a gradient";
    EXPECT_LT((b_fast - b_dense).norm(), 1e-9 * b_dense.norm()) << what;
  };
  MarginalizationInfo first = collect(0, nullptr);
  const auto fast0 = first.Marginalize();
  first.set_linearization(MarginalizationInfo::Linearization::kDense);
  const auto dense0 = first.Marginalize();
  expect_same(*fast0, *dense0, "frame 0");
  for (size_t i = 1; i < p.pose.size(); ++i)  // the next marginalization sees the prior away from x0
    PoseToBlock(PoseFromBlock(p.pose[i].data()).Plus((Vec6() << 0.01, -0.02, 0.01, 0.05, -0.04, 0.03).finished()),
                p.pose[i].data());
  MarginalizationInfo second = collect(1, dense0);
  const auto fast1 = second.Marginalize();
  second.set_linearization(MarginalizationInfo::Linearization::kDense);
  expect_same(*fast1, *second.Marginalize(), "frame 1 with the first prior");
}

}  // namespace
}  // namespace dkvins::backend
