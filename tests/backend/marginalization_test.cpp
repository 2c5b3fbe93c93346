#include "backend/marginalization.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/crs_matrix.h>
#include <gtest/gtest.h>

#include "backend/parameter_blocks.h"
#include "core/pose_manifold.h"
#include "backend/reprojection_factors.h"
#include "core/error.h"
#include "core/lie.h"
#include "support/numeric_diff.h"

namespace dkvins::backend {
namespace {

using test::NumericJacobian;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// ------------------------------------------------------------------ test-only factors

// r = A [x_1; ...; x_n] - z over Euclidean blocks: a linear-Gaussian factor.
class LinearFactor : public ceres::CostFunction {
 public:
  LinearFactor(Eigen::MatrixXd A, Eigen::VectorXd z, const std::vector<int>& sizes) : A_(std::move(A)), z_(std::move(z)) {
    for (int s : sizes) mutable_parameter_block_sizes()->push_back(s);
    set_num_residuals(static_cast<int>(z_.size()));
  }
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    Eigen::VectorXd x(A_.cols());
    int off = 0;
    for (size_t k = 0; k < parameter_block_sizes().size(); ++k) {
      const int s = parameter_block_sizes()[k];
      x.segment(off, s) = Eigen::Map<const Eigen::VectorXd>(p[k], s);
      if (jacobians && jacobians[k])
        Eigen::Map<RowMatrix>(jacobians[k], num_residuals(), s) = A_.middleCols(off, s);
      off += s;
    }
    Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()) = A_ * x - z_;
    return true;
  }

 private:
  Eigen::MatrixXd A_;
  Eigen::VectorXd z_;
};

// r = sqrt_w * (T [-] T0) on a pose block (fixes the gauge in the simulated problems).
class PosePriorFactor : public ceres::SizedCostFunction<6, 7> {
 public:
  PosePriorFactor(const SE3& T0, double sqrt_w) : T0_(T0), sqrt_w_(sqrt_w) {}
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const Vec6 d = PoseFromBlock(p[0]).Minus(T0_);
    Eigen::Map<Vec6> r(residuals);
    r = sqrt_w_ * d;
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
      J.setZero();
      J.leftCols<6>().setIdentity();
      J.block<3, 3>(3, 3) = so3::RightJacobianInverse(d.tail<3>());
      J *= sqrt_w_;
    }
    return true;
  }

 private:
  SE3 T0_;
  double sqrt_w_;
};

struct Factor {
  std::shared_ptr<const ceres::CostFunction> cost;
  std::shared_ptr<const ceres::LossFunction> loss;
  std::vector<double*> blocks;
};

ceres::Problem::Options NonOwning() {
  ceres::Problem::Options o;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

void AddFactor(ceres::Problem& problem, const Factor& f) {
  problem.AddResidualBlock(const_cast<ceres::CostFunction*>(f.cost.get()),
                           const_cast<ceres::LossFunction*>(f.loss.get()), f.blocks);
}

void SolveTight(ceres::Problem& problem) {
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.max_num_iterations = 200;
  opt.function_tolerance = 1e-16;
  opt.gradient_tolerance = 1e-16;
  opt.parameter_tolerance = 1e-16;
  opt.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
}

// ------------------------------------------------------------------ linear-Gaussian chain

// States x_0..x_4 (3-vectors) and landmarks l_0..l_9 (2-vectors) with random linear factors:
// odometry between consecutive states, landmark factors to states, a prior on x_0.
struct LinearProblem {
  std::array<std::array<double, 3>, 5> x{};
  std::array<std::array<double, 2>, 10> l{};
  struct Ref {
    std::vector<int> xs, ls;  // which states / landmarks, in block order
    std::shared_ptr<const ceres::CostFunction> cost;
  };
  std::vector<Ref> factors;
  static int Anchor(int landmark) { return landmark / 2; }  // first state that sees it

  explicit LinearProblem(unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    auto rand_mat = [&](int r, int c) {
      Eigen::MatrixXd A(r, c);
      for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j) A(i, j) = n(rng);
      return A;
    };
    auto rand_vec = [&](int r) { return Eigen::VectorXd(rand_mat(r, 1)); };
    factors.push_back({{0}, {}, std::make_shared<LinearFactor>(rand_mat(3, 3), rand_vec(3), std::vector<int>{3})});
    for (int i = 0; i + 1 < 5; ++i)
      factors.push_back(
          {{i, i + 1}, {}, std::make_shared<LinearFactor>(rand_mat(3, 6), rand_vec(3), std::vector<int>{3, 3})});
    for (int j = 0; j < 10; ++j)
      for (int i = Anchor(j); i < std::min(5, Anchor(j) + 3); ++i)
        factors.push_back(
            {{i}, {j}, std::make_shared<LinearFactor>(rand_mat(2, 5), rand_vec(2), std::vector<int>{3, 2})});
    for (auto& v : x)
      for (double& d : v) d = n(rng);
    for (auto& v : l)
      for (double& d : v) d = n(rng);
  }

  std::vector<double*> Blocks(const Ref& f) {
    std::vector<double*> b;
    for (int i : f.xs) b.push_back(x[i].data());
    for (int j : f.ls) b.push_back(l[j].data());
    return b;
  }
};

double MaxDiff(const double* a, const double* b, int n) {
  double m = 0;
  for (int i = 0; i < n; ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST(Marginalization, LinearGaussianIsExactAtAnyLinearizationPoint) {
  for (unsigned seed : {1u, 2u, 3u}) {
    LinearProblem full(seed);
    LinearProblem work = full;  // same factors and initial values, separate memory
    {
      ceres::Problem problem(NonOwning());
      for (auto& f : full.factors) AddFactor(problem, {f.cost, nullptr, full.Blocks(f)});
      SolveTight(problem);
    }
    // Marginalize x_0 and the landmarks first seen by it, at the (non-optimal) initial values.
    MarginalizationInfo info;
    std::vector<LinearProblem::Ref> kept;
    for (auto& f : work.factors) {
      std::vector<int> drop;
      int k = 0;
      for (int i : f.xs) {
        if (i == 0) drop.push_back(k);
        ++k;
      }
      for (int j : f.ls) {
        if (LinearProblem::Anchor(j) == 0) drop.push_back(k);
        ++k;
      }
      const bool touches = !drop.empty() || std::find(f.xs.begin(), f.xs.end(), 0) != f.xs.end();
      if (touches) {
        info.AddResidualBlock(f.cost, nullptr, work.Blocks(f), drop);
      } else {
        kept.push_back(f);
      }
    }
    auto prior = info.Marginalize();
    ASSERT_EQ(prior->parameter_blocks().size(), 2u);  // x_1, x_2 see x_0 or l_0, l_1
    EXPECT_EQ(prior->parameter_blocks()[0], work.x[1].data());
    EXPECT_EQ(prior->parameter_blocks()[1], work.x[2].data());
    EXPECT_EQ(prior->rank(), 6);

    // Reduced problem from a different starting point.
    for (auto& v : work.x) v = {5, -5, 5};
    ceres::Problem problem(NonOwning());
    for (auto& f : kept) AddFactor(problem, {f.cost, nullptr, work.Blocks(f)});
    MarginalizationFactor prior_factor(prior);
    problem.AddResidualBlock(&prior_factor, nullptr, prior->parameter_blocks());
    SolveTight(problem);
    for (int i = 1; i < 5; ++i) EXPECT_LT(MaxDiff(work.x[i].data(), full.x[i].data(), 3), 1e-8) << "x" << i;
    for (int j = 2; j < 10; ++j) EXPECT_LT(MaxDiff(work.l[j].data(), full.l[j].data(), 2), 1e-8) << "l" << j;
  }
}

TEST(Marginalization, ChainedPriorsEqualBatch) {
  // Marginalize x_0 (+ l_0, l_1), then with that prior as a residual block x_1 (+ l_2, l_3),
  // shifting the window (new addresses) in between: the rest must equal the batch solution.
  LinearProblem full(7);
  {
    ceres::Problem problem(NonOwning());
    for (auto& f : full.factors) AddFactor(problem, {f.cost, nullptr, full.Blocks(f)});
    SolveTight(problem);
  }
  LinearProblem a(7);
  MarginalizationInfo info1;
  std::vector<LinearProblem::Ref> rest;
  for (auto& f : a.factors) {
    const bool touches0 = std::find(f.xs.begin(), f.xs.end(), 0) != f.xs.end() ||
                          (!f.ls.empty() && LinearProblem::Anchor(f.ls[0]) == 0);
    if (!touches0) {
      rest.push_back(f);
      continue;
    }
    std::vector<int> drop;
    for (size_t k = 0; k < f.xs.size(); ++k)
      if (f.xs[k] == 0) drop.push_back(static_cast<int>(k));
    for (size_t k = 0; k < f.ls.size(); ++k) drop.push_back(static_cast<int>(f.xs.size() + k));
    info1.AddResidualBlock(f.cost, nullptr, a.Blocks(f), drop);
  }
  auto prior1 = info1.Marginalize();
  // Window shift: copy everything into a second store and re-point the prior.
  LinearProblem b = a;
  std::unordered_map<const double*, double*> shift;
  for (int i = 0; i < 5; ++i) shift[a.x[i].data()] = b.x[i].data();
  prior1->Remap(shift);
  EXPECT_EQ(prior1->parameter_blocks()[0], b.x[1].data());
  // Second marginalization: x_1 and the landmarks it anchors, plus the previous prior.
  MarginalizationInfo info2;
  info2.AddResidualBlock(std::make_shared<MarginalizationFactor>(prior1), nullptr, prior1->parameter_blocks(), {0});
  std::vector<LinearProblem::Ref> rest2;
  for (auto& f : rest) {
    const bool touches1 = std::find(f.xs.begin(), f.xs.end(), 1) != f.xs.end() ||
                          (!f.ls.empty() && LinearProblem::Anchor(f.ls[0]) == 1);
    if (!touches1) {
      rest2.push_back(f);
      continue;
    }
    std::vector<int> drop;
    for (size_t k = 0; k < f.xs.size(); ++k)
      if (f.xs[k] == 1) drop.push_back(static_cast<int>(k));
    for (size_t k = 0; k < f.ls.size(); ++k) drop.push_back(static_cast<int>(f.xs.size() + k));
    info2.AddResidualBlock(f.cost, nullptr, b.Blocks(f), drop);
  }
  auto prior2 = info2.Marginalize();
  ceres::Problem problem(NonOwning());
  for (auto& f : rest2) AddFactor(problem, {f.cost, nullptr, b.Blocks(f)});
  MarginalizationFactor pf(prior2);
  problem.AddResidualBlock(&pf, nullptr, prior2->parameter_blocks());
  SolveTight(problem);
  for (int i = 2; i < 5; ++i) EXPECT_LT(MaxDiff(b.x[i].data(), full.x[i].data(), 3), 1e-8) << "x" << i;
  for (int j = 4; j < 10; ++j) EXPECT_LT(MaxDiff(b.l[j].data(), full.l[j].data(), 2), 1e-8) << "l" << j;
}

// ------------------------------------------------------------------ stereo visual window

constexpr int kPoses = 5;
constexpr int kLandmarks = 40;
constexpr double kFocal = 460.0;
constexpr double kSigmaPx = 1.5;

struct VisualState {
  std::array<std::array<double, 7>, kPoses> pose{};
  std::array<std::array<double, 1>, kLandmarks> rho{};
};

// A stereo rig moving along a line with 40 landmarks; landmark l is anchored in frame l % 5
// and seen by every later frame (left + right) and by the right camera of its anchor frame.
struct VisualProblem {
  SE3 T_B_C0, T_B_C1;
  std::array<double, 7> ex0{}, ex1{};
  std::vector<SE3> T_W_B;
  VisualState truth, init;
  struct Obs {
    int kind;  // 0 mono two-frame, 1 stereo two-frame, 2 stereo one-frame, 3 pose prior
    int i, j, l;
    std::shared_ptr<const ceres::CostFunction> cost;
    std::shared_ptr<const ceres::LossFunction> loss;
  };
  std::vector<Obs> obs;
  static int Anchor(int l) { return l % kPoses; }

  explicit VisualProblem(unsigned seed, int num_outliers) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Mat3 R_B_C = (Mat3() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();  // camera z = body x
    T_B_C0 = SE3(R_B_C, Vec3(0.05, 0.03, -0.01));
    T_B_C1 = T_B_C0 * SE3(Quat::Identity(), Vec3(0.11, 0, 0));
    PoseToBlock(T_B_C0, ex0.data());
    PoseToBlock(T_B_C1, ex1.data());
    for (int k = 0; k < kPoses; ++k) {
      T_W_B.push_back(SE3(so3::ExpQuat(Vec3(0.01 * k, -0.02 * k, 0.05 * std::sin(k))),
                          Vec3(0.4 * k, 0.1 * std::sin(k), 0.02 * k)));
      PoseToBlock(T_W_B[k], truth.pose[k].data());
      PoseToBlock(T_W_B[k].Plus((Vec6() << 0.05 * n(rng), 0.05 * n(rng), 0.05 * n(rng), 0.02 * n(rng),
                                 0.02 * n(rng), 0.02 * n(rng))
                                    .finished()),
                  init.pose[k].data());
    }
    const double sqrt_info = ReprojectionNoise{kFocal, kSigmaPx}.SqrtInformation();
    auto huber = std::make_shared<ceres::HuberLoss>(1.0);
    auto noisy = [&](const Vec3& p_C) {
      return Vec2(p_C.head<2>() / p_C.z() + (kSigmaPx / kFocal) * Vec2(n(rng), n(rng)));
    };
    std::vector<int> outlier_ids;
    for (int l = 0; l < kLandmarks; ++l) {
      const Vec3 p_W(3.0 + 5.0 * u(rng), -2.0 + 4.0 * u(rng), -1.5 + 3.0 * u(rng));
      const int a = Anchor(l);
      const SE3 T_W_Ca = T_W_B[a] * T_B_C0;
      const Vec3 p_Ca = T_W_Ca.Inverse() * p_W;
      const Vec2 xy_a = p_Ca.head<2>() / p_Ca.z();  // anchor measurement taken as exact
      truth.rho[l][0] = 1.0 / p_Ca.z();
      init.rho[l][0] = truth.rho[l][0] * (1.0 + 0.1 * n(rng));
      obs.push_back({2, a, a, l,
                     std::make_shared<ProjectionOneFrameTwoCamFactor>(
                         xy_a, noisy((T_W_B[a] * T_B_C1).Inverse() * p_W), sqrt_info),
                     huber});
      for (int j = a + 1; j < kPoses; ++j) {
        Vec2 xy0 = noisy((T_W_B[j] * T_B_C0).Inverse() * p_W);
        if (static_cast<int>(outlier_ids.size()) < num_outliers && l % 7 == 0) {
          xy0 += Vec2(15.0 / kFocal, -10.0 / kFocal);  // a gross outlier, handled by Huber
          outlier_ids.push_back(l);
        }
        obs.push_back({0, a, j, l, std::make_shared<ProjectionTwoFrameOneCamFactor>(xy_a, xy0, sqrt_info), huber});
        obs.push_back({1, a, j, l,
                       std::make_shared<ProjectionTwoFrameTwoCamFactor>(
                           xy_a, noisy((T_W_B[j] * T_B_C1).Inverse() * p_W), sqrt_info),
                       nullptr});
      }
    }
    obs.push_back({3, 0, 0, -1, std::make_shared<PosePriorFactor>(T_W_B[0], 100.0), nullptr});
  }

  // Blocks of an observation, with pose k stored at pose_slot(k) and landmarks in state s.
  std::vector<double*> Blocks(const Obs& o, VisualState& s, int pose_shift = 0) {
    auto P = [&](int k) { return s.pose[k - pose_shift].data(); };
    switch (o.kind) {
      case 0: return {P(o.i), P(o.j), ex0.data(), s.rho[o.l].data()};
      case 1: return {P(o.i), P(o.j), ex0.data(), ex1.data(), s.rho[o.l].data()};
      case 2: return {ex0.data(), ex1.data(), s.rho[o.l].data()};
      default: return {P(o.i)};
    }
  }
  // Observations touching pose 0 or a landmark anchored in frame 0.
  static bool TouchesFirst(const Obs& o) { return o.i == 0 || o.j == 0 || (o.l >= 0 && Anchor(o.l) == 0); }
  // Indices into Blocks(o, s) of what marginalizing frame 0 drops: pose 0 and o's landmark.
  std::vector<int> FirstFrameDrops(const Obs& o, VisualState& s) {
    const std::vector<double*> blocks = Blocks(o, s);
    std::vector<int> drop;
    for (size_t k = 0; k < blocks.size(); ++k)
      if (blocks[k] == s.pose[0].data() || (o.l >= 0 && blocks[k] == s.rho[o.l].data())) drop.push_back(static_cast<int>(k));
    return drop;
  }

  void SetUpBlocks(ceres::Problem& problem, VisualState& s, PoseManifold* manifold, int first_pose) {
    for (int k = first_pose; k < kPoses; ++k) problem.SetManifold(s.pose[k - first_pose].data(), manifold);
    problem.SetParameterBlockConstant(ex0.data());
    problem.SetParameterBlockConstant(ex1.data());
  }
};

double PoseError(const double* a, const double* b) {
  return PoseFromBlock(a).Minus(PoseFromBlock(b)).lpNorm<Eigen::Infinity>();
}

TEST(Marginalization, VisualWindowMatchesFullBatchAtOptimum) {
  for (unsigned seed : {21u, 22u}) {
    VisualProblem vp(seed, 3);
    PoseManifold manifold;
    // Full batch.
    VisualState full = vp.init;
    {
      ceres::Problem problem(NonOwning());
      for (const auto& o : vp.obs) AddFactor(problem, {o.cost, o.loss, vp.Blocks(o, full)});
      vp.SetUpBlocks(problem, full, &manifold, 0);
      SolveTight(problem);
    }
    for (int k = 0; k < kPoses; ++k) EXPECT_LT(PoseError(full.pose[k].data(), vp.truth.pose[k].data()), 0.05);

    // Marginalize pose 0 and its landmarks at the full-batch optimum.
    VisualState work = full;
    MarginalizationInfo info;
    for (const auto& o : vp.obs) {
      if (!VisualProblem::TouchesFirst(o)) continue;
      const std::vector<double*> blocks = vp.Blocks(o, work);
      info.AddResidualBlock(o.cost, o.loss, blocks, vp.FirstFrameDrops(o, work));
    }
    auto prior = info.Marginalize();
    // Kept: poses 1..4 and both extrinsics.
    ASSERT_EQ(prior->parameter_blocks().size(), 6u);
    EXPECT_EQ(prior->tangent_dim(), 36);
    // The prior's gradient J^T r balances the kept factors' gradient at the optimum: not 0.
    EXPECT_GT(prior->residual().norm(), 0.0);

    // Shift the window: pose k -> slot k-1, all landmarks to new memory; extrinsics stay.
    VisualState shifted{};
    std::unordered_map<const double*, double*> shift = {{vp.ex0.data(), vp.ex0.data()},
                                                        {vp.ex1.data(), vp.ex1.data()}};
    for (int k = 1; k < kPoses; ++k) {
      shifted.pose[k - 1] = work.pose[k];
      shift[work.pose[k].data()] = shifted.pose[k - 1].data();
    }
    shifted.rho = work.rho;
    prior->Remap(shift);
    // Start the reduced problem away from the optimum.
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int k = 0; k + 1 < kPoses; ++k) {
      Vec6 d;
      for (int i = 0; i < 6; ++i) d(i) = 0.02 * n(rng);
      PoseToBlock(PoseFromBlock(shifted.pose[k].data()).Plus(d), shifted.pose[k].data());
    }
    for (auto& r : shifted.rho) r[0] *= 1.05;

    ceres::Problem problem(NonOwning());
    for (const auto& o : vp.obs)
      if (!VisualProblem::TouchesFirst(o)) AddFactor(problem, {o.cost, o.loss, vp.Blocks(o, shifted, 1)});
    MarginalizationFactor pf(prior);
    problem.AddResidualBlock(&pf, nullptr, prior->parameter_blocks());
    vp.SetUpBlocks(problem, shifted, &manifold, 1);
    SolveTight(problem);
    for (int k = 1; k < kPoses; ++k)
      EXPECT_LT(PoseError(shifted.pose[k - 1].data(), full.pose[k].data()), 1e-6) << "pose " << k;
    for (int l = 0; l < kLandmarks; ++l)
      if (VisualProblem::Anchor(l) != 0) {
        EXPECT_NEAR(shifted.rho[l][0], full.rho[l][0], 1e-6 * full.rho[l][0]) << "landmark " << l;
      }
  }
}

// Dense reference: J, r of the marginalized residual blocks from Ceres itself (tangent-space,
// loss-corrected), Schur complement by hand; compare with the prior's H* and b*.
TEST(Marginalization, PriorEqualsDenseSchurComplementWithRobustLoss) {
  VisualProblem vp(31, 4);
  VisualState s = vp.init;  // far from the optimum: large residuals, Huber active
  PoseManifold manifold;
  ceres::Problem problem(NonOwning());
  MarginalizationInfo info;
  std::vector<ceres::ResidualBlockId> ids;
  for (const auto& o : vp.obs) {
    if (!VisualProblem::TouchesFirst(o)) continue;
    const std::vector<double*> blocks = vp.Blocks(o, s);
    info.AddResidualBlock(o.cost, o.loss, blocks, vp.FirstFrameDrops(o, s));
    ids.push_back(problem.AddResidualBlock(const_cast<ceres::CostFunction*>(o.cost.get()),
                                           const_cast<ceres::LossFunction*>(o.loss.get()), blocks));
  }
  for (int k = 0; k < kPoses; ++k)
    if (problem.HasParameterBlock(s.pose[k].data())) problem.SetManifold(s.pose[k].data(), &manifold);
  problem.SetManifold(vp.ex0.data(), &manifold);
  problem.SetManifold(vp.ex1.data(), &manifold);
  auto prior = info.Marginalize();

  // Column order: dropped (pose 0, landmarks anchored in 0), then the prior's kept blocks.
  std::vector<double*> order = {s.pose[0].data()};
  for (int l = 0; l < kLandmarks; ++l)
    if (VisualProblem::Anchor(l) == 0) order.push_back(s.rho[l].data());
  const int m = 6 + kLandmarks / kPoses;
  for (double* b : prior->parameter_blocks()) order.push_back(b);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  eo.residual_blocks = ids;
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  double cost = 0;
  ASSERT_TRUE(problem.Evaluate(eo, &cost, &residuals, nullptr, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int idx = crs.rows[r]; idx < crs.rows[r + 1]; ++idx) J(r, crs.cols[idx]) = crs.values[idx];
  const Eigen::VectorXd r = Eigen::Map<Eigen::VectorXd>(residuals.data(), residuals.size());
  const int n = crs.num_cols;
  const int k = n - m;
  ASSERT_EQ(k, prior->tangent_dim());
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd b = -J.transpose() * r;
  const Eigen::MatrixXd Hmm_inv = H.topLeftCorner(m, m).inverse();
  const Eigen::MatrixXd Hs = H.bottomRightCorner(k, k) - H.bottomLeftCorner(k, m) * Hmm_inv * H.topRightCorner(m, k);
  const Eigen::VectorXd bs = b.tail(k) - H.bottomLeftCorner(k, m) * Hmm_inv * b.head(m);

  EXPECT_LT((prior->Information() - Hs).norm(), 1e-9 * Hs.norm());
  const Eigen::VectorXd prior_b = -prior->jacobian().transpose() * prior->residual();
  EXPECT_LT((prior_b - bs).norm(), 1e-8 * std::max(1.0, bs.norm())) << (prior_b - bs).transpose();
  // Only relative camera poses are observed by these factors: the left extrinsic trades off
  // against the kept body poses (6 dims), and with both extrinsics free the stereo baseline,
  // hence the scale, is free too (1 dim): rank k - 7.
  EXPECT_EQ(prior->rank(), k - 7);
  // Sanity: the robust loss really changed something (compare without it).
  MarginalizationInfo plain;
  for (const auto& o : vp.obs) {
    if (!VisualProblem::TouchesFirst(o)) continue;
    const std::vector<double*> blocks = vp.Blocks(o, s);
    plain.AddResidualBlock(o.cost, nullptr, blocks, vp.FirstFrameDrops(o, s));
  }
  EXPECT_GT((plain.Marginalize()->Information() - Hs).norm(), 1e-3 * Hs.norm());
}

// Blocks held constant (SetConstant: the estimator's fixed extrinsics) leave the prior of the other
// kept blocks as it is with them kept: the same H* and b* on those rows, without the constant ones.
TEST(MarginalizationInfo, ConstantBlocksLeaveTheOtherBlocksPriorUnchanged) {
  for (const auto how : {MarginalizationInfo::Linearization::kWindowSolver, MarginalizationInfo::Linearization::kDense}) {
    VisualProblem vp(31, 4);
    VisualState s = vp.init;  // Huber active on the outliers
    auto build = [&](bool constant_extrinsics) {
      MarginalizationInfo info;
      info.set_linearization(how);
      if (constant_extrinsics) {
        info.SetConstant(vp.ex0.data());
        info.SetConstant(vp.ex1.data());
      }
      for (const auto& o : vp.obs) {
        if (!VisualProblem::TouchesFirst(o)) continue;
        const std::vector<double*> blocks = vp.Blocks(o, s);
        info.AddResidualBlock(o.cost, o.loss, blocks, vp.FirstFrameDrops(o, s));
      }
      return info.Marginalize();
    };
    const auto full = build(false), reduced = build(true);
    // The full prior's rows of every block but the extrinsics, in the reduced prior's order.
    std::vector<int> rows;
    for (double* b : reduced->parameter_blocks()) {
      ASSERT_NE(b, vp.ex0.data());
      ASSERT_NE(b, vp.ex1.data());
      const auto& fb = full->parameter_blocks();
      const size_t k = std::find(fb.begin(), fb.end(), b) - fb.begin();
      ASSERT_LT(k, fb.size());
      for (int d = 0; d < full->tangent_sizes()[k]; ++d) rows.push_back(full->tangent_offsets()[k] + d);
    }
    ASSERT_EQ(static_cast<int>(rows.size()), reduced->tangent_dim());
    ASSERT_EQ(reduced->tangent_dim(), full->tangent_dim() - 12);
    const int k = reduced->tangent_dim();
    const Eigen::VectorXd full_b = -full->jacobian().transpose() * full->residual();
    const Eigen::VectorXd reduced_b = -reduced->jacobian().transpose() * reduced->residual();
    Eigen::MatrixXd H(k, k);
    Eigen::VectorXd b(k);
    for (int i = 0; i < k; ++i) {
      b(i) = full_b(rows[i]);
      for (int j = 0; j < k; ++j) H(i, j) = full->Information()(rows[i], rows[j]);
    }
    EXPECT_LT((reduced->Information() - H).norm(), 1e-9 * H.norm());
    EXPECT_LT((reduced_b - b).norm(), 1e-8 * std::max(1.0, b.norm()));
  }
  // A block cannot be both constant and dropped.
  std::array<double, 3> a{}, c{};
  MarginalizationInfo bad;
  bad.AddResidualBlock(std::make_shared<LinearFactor>(Eigen::MatrixXd::Identity(3, 6), Eigen::VectorXd::Zero(3),
                                                      std::vector<int>{3, 3}),
                       nullptr, {a.data(), c.data()}, {0});
  bad.SetConstant(a.data());
  EXPECT_THROW(bad.Marginalize(), Error);
}

// ------------------------------------------------------------------ factor, remap, errors

std::shared_ptr<MarginalizationPrior> SmallPosePrior(std::array<double, 7>& pose, std::array<double, 3>& v,
                                                     std::array<double, 2>& dropped) {
  // A pose, a vector and a dropped vector tied by a random linear factor plus a pose factor.
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  PoseToBlock(SE3(so3::ExpQuat(Vec3(0.3, -0.2, 0.5)), Vec3(1, 2, 3)), pose.data());
  v = {0.5, -1.0, 2.0};
  dropped = {0.1, 0.2};
  Eigen::MatrixXd A(5, 5);
  for (int i = 0; i < 25; ++i) A(i / 5, i % 5) = n(rng);
  MarginalizationInfo info;
  info.AddResidualBlock(std::make_shared<LinearFactor>(A, Eigen::VectorXd::Ones(5), std::vector<int>{3, 2}), nullptr,
                        {v.data(), dropped.data()}, {1});
  info.AddResidualBlock(std::make_shared<PosePriorFactor>(SE3(so3::ExpQuat(Vec3(0.1, 0.1, 0.1)), Vec3(0, 1, 0)), 3.0),
                        nullptr, {pose.data()});
  Eigen::MatrixXd B(4, 5);
  for (int i = 0; i < 20; ++i) B(i / 5, i % 5) = n(rng);
  info.AddResidualBlock(std::make_shared<LinearFactor>(B, Eigen::VectorXd::Zero(4), std::vector<int>{3, 2}), nullptr,
                        {v.data(), dropped.data()});
  return info.Marginalize();
}

TEST(MarginalizationFactor, JacobianMatchesNumericAwayFromLinearizationPoint) {
  std::array<double, 7> pose;
  std::array<double, 3> v;
  std::array<double, 2> dropped;
  auto prior = SmallPosePrior(pose, v, dropped);
  ASSERT_EQ(prior->parameter_blocks().size(), 2u);
  EXPECT_EQ(prior->tangent_dim(), 9);
  MarginalizationFactor f(prior);
  EXPECT_EQ(f.num_residuals(), 9);
  EXPECT_EQ(f.parameter_block_sizes(), (std::vector<int32_t>{3, 7}));  // first appearance order
  // At x0 the residual is the stored one.
  {
    const double* p[2] = {v.data(), pose.data()};
    Eigen::VectorXd r(9);
    ASSERT_TRUE(f.Evaluate(p, r.data(), nullptr));
    EXPECT_LT((r - prior->residual()).norm(), 1e-12);
  }
  // Move well away (large rotation so Jr^-1 matters) and compare with numeric derivatives.
  PoseManifold manifold;
  std::array<double, 7> x_pose;
  const Vec6 d0 = (Vec6() << 0.3, -0.2, 0.1, 0.4, -0.6, 0.3).finished();
  manifold.Plus(pose.data(), d0.data(), x_pose.data());
  std::array<double, 3> x_v = {v[0] + 0.3, v[1] - 0.1, v[2] + 0.2};
  auto eval = [&](const std::array<double, 3>& vv, const std::array<double, 7>& pp) {
    const double* p[2] = {vv.data(), pp.data()};
    Eigen::VectorXd r(9);
    EXPECT_TRUE(f.Evaluate(p, r.data(), nullptr));
    return r;
  };
  RowMatrix Jv(9, 3), Jp(9, 7);
  double* jac[2] = {Jv.data(), Jp.data()};
  const double* p[2] = {x_v.data(), x_pose.data()};
  Eigen::VectorXd r(9);
  ASSERT_TRUE(f.Evaluate(p, r.data(), jac));
  const Eigen::MatrixXd Jp_num = NumericJacobian(
      [&](const Eigen::VectorXd& d) {
        std::array<double, 7> moved;
        manifold.Plus(x_pose.data(), d.data(), moved.data());
        return eval(x_v, moved);
      },
      6);
  const Eigen::MatrixXd Jv_num = NumericJacobian(
      [&](const Eigen::VectorXd& d) {
        std::array<double, 3> moved = x_v;
        for (int i = 0; i < 3; ++i) moved[i] += d(i);
        return eval(moved, x_pose);
      },
      3);
  EXPECT_LT((Jp.leftCols(6) - Jp_num).norm(), 1e-7 * std::max(1.0, Jp_num.norm())) << Jp << "\n\n" << Jp_num;
  EXPECT_EQ(Jp.col(6).norm(), 0.0);
  EXPECT_LT((Eigen::MatrixXd(Jv) - Jv_num).norm(), 1e-7 * std::max(1.0, Jv_num.norm()));
  // Gradient check of the prior's quadratic model: J^T J equals the information.
  EXPECT_LT((prior->jacobian().transpose() * prior->jacobian() - prior->Information()).norm(), 1e-12);
}

TEST(MarginalizationPrior, RemapRepointsBlocksAndRejectsBadMaps) {
  std::array<double, 7> pose;
  std::array<double, 3> v;
  std::array<double, 2> dropped;
  auto prior = SmallPosePrior(pose, v, dropped);
  MarginalizationFactor f(prior);
  std::array<double, 7> pose2 = pose;
  std::array<double, 3> v2 = v;
  // Shift both values by the same perturbation, so residuals must agree after re-pointing.
  pose2[0] += 0.1;
  v2[1] -= 0.2;
  // Missing entry: throws and leaves the prior untouched.
  EXPECT_THROW(prior->Remap({{v.data(), v2.data()}}), Error);
  EXPECT_EQ(prior->parameter_blocks()[0], v.data());
  EXPECT_EQ(prior->parameter_blocks()[1], pose.data());
  // Two blocks onto one address.
  EXPECT_THROW(prior->Remap({{v.data(), v2.data()}, {pose.data(), v2.data()}}), Error);
  prior->Remap({{v.data(), v2.data()}, {pose.data(), pose2.data()}, {dropped.data(), dropped.data()}});
  EXPECT_EQ(prior->parameter_blocks()[0], v2.data());
  EXPECT_EQ(prior->parameter_blocks()[1], pose2.data());
  // The factor evaluates through whatever pointers it is given: use the re-pointed ones.
  const std::vector<double*>& blocks = prior->parameter_blocks();
  Eigen::VectorXd r(9);
  ASSERT_TRUE(f.Evaluate(blocks.data(), r.data(), nullptr));
  Eigen::VectorXd dx(9);
  dx << 0, -0.2, 0, 0.1, 0, 0, 0, 0, 0;
  EXPECT_LT((r - (prior->residual() + prior->jacobian() * dx)).norm(), 1e-12);
  // And in a Ceres problem built from the new addresses, the old ones are not referenced.
  ceres::Problem problem(NonOwning());
  PoseManifold manifold;
  problem.AddResidualBlock(&f, nullptr, prior->parameter_blocks());
  problem.SetManifold(pose2.data(), &manifold);
  EXPECT_TRUE(problem.HasParameterBlock(v2.data()));
  EXPECT_FALSE(problem.HasParameterBlock(v.data()));
  // The prior alone (full rank here) can be driven to zero residual.
  EXPECT_EQ(prior->rank(), 9);
  SolveTight(problem);
  ASSERT_TRUE(f.Evaluate(blocks.data(), r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-8);
}

TEST(MarginalizationInfo, RejectsBadInput) {
  std::array<double, 3> a{}, b{};
  std::array<double, 2> c{};
  auto f33 = std::make_shared<LinearFactor>(Eigen::MatrixXd::Identity(3, 6), Eigen::VectorXd::Zero(3),
                                            std::vector<int>{3, 3});
  MarginalizationInfo info;
  EXPECT_THROW(info.AddResidualBlock(f33, nullptr, {a.data()}), Error);                      // count
  EXPECT_THROW(info.AddResidualBlock(f33, nullptr, {a.data(), b.data()}, {2}), Error);       // index
  EXPECT_THROW(info.AddResidualBlock(nullptr, nullptr, {a.data(), b.data()}), Error);        // no cost
  EXPECT_THROW(info.AddResidualBlock(f33, nullptr, {a.data(), nullptr}), Error);             // null block
  info.AddResidualBlock(f33, nullptr, {a.data(), b.data()}, {0, 1});
  auto f32 = std::make_shared<LinearFactor>(Eigen::MatrixXd::Identity(2, 5), Eigen::VectorXd::Zero(2),
                                            std::vector<int>{3, 2});
  EXPECT_THROW(info.AddResidualBlock(f32, nullptr, {c.data(), a.data()}), Error);  // size clash
  EXPECT_THROW(info.Marginalize(), Error);  // everything dropped
  EXPECT_THROW(MarginalizationFactor(nullptr), Error);
}

}  // namespace
}  // namespace dkvins::backend
