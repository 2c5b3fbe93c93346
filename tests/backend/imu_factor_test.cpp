#include "backend/imu_factor.h"

#include <array>
#include <memory>
#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "backend/parameter_blocks.h"
#include "core/pose_manifold.h"
#include "imu/analytic_imu_trajectory.h"
#include "support/numeric_diff.h"

namespace dkvins::backend {
namespace {

using imu::NavState;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Vec15 = Eigen::Matrix<double, 15, 1>;

constexpr Timestamp kTi = 3'000'000'000, kTj = 3'500'000'000, kStep = 5'000'000;

struct Blocks {
  double pose_i[7], sb_i[9], pose_j[7], sb_j[9];
  // Pointers into *this (recomputed, so copies of a Blocks point at their own arrays).
  std::array<double*, 4> ptr() { return {pose_i, sb_i, pose_j, sb_j}; }
};

void ToBlocks(const NavState& s, double* pose, double* sb) {
  PoseToBlock(s.T_W_B, pose);
  Eigen::Map<Vec9> m(sb);
  m << s.v_W, s.bg, s.ba;
}

Blocks MakeBlocks(const NavState& i, const NavState& j) {
  Blocks b;
  ToBlocks(i, b.pose_i, b.sb_i);
  ToBlocks(j, b.pose_j, b.sb_j);
  return b;
}

std::shared_ptr<imu::Preintegration> MakePreintegration(const test::AnalyticImuTrajectory& traj, const Vec3& bg,
                                                        const Vec3& ba) {
  auto p = std::make_shared<imu::Preintegration>(bg, ba, ImuNoise{});
  p->Add(traj.Samples(kTi, kTj, kStep));
  return p;
}

Vec15 EvalResidual(const ImuFactor& f, Blocks& b) {
  Vec15 r;
  EXPECT_TRUE(f.Evaluate(b.ptr().data(), r.data(), nullptr));
  return r;
}

TEST(ImuFactor, ResidualVanishesAtTrueStates) {
  const test::AnalyticImuTrajectory traj;
  const ImuFactor f(MakePreintegration(traj, traj.bg, traj.ba));
  Blocks b = MakeBlocks(traj.State(kTi), traj.State(kTj));
  const Vec15 r = EvalResidual(f, b);
  // Whitened: integration error (~1e-6) against sigmas of ~1e-4..1e-3.
  EXPECT_LT(r.norm(), 0.1) << r.transpose();
  // Unwhitened residual from the same code path.
  EXPECT_LT(f.preintegration().Evaluate(traj.State(kTi), traj.State(kTj)).norm(), 1e-5);
  // A 1 cm error in p_j is many sigmas.
  b.pose_j[0] += 0.01;
  EXPECT_GT(EvalResidual(f, b).norm(), 5.0);
}

// Every Jacobian block against central differences through PoseManifold::Plus (poses) and
// plain addition (speed/bias), at states away from the truth and biases away from the
// linearization point (so the bias-correction terms are exercised).
TEST(ImuFactor, JacobiansMatchNumeric) {
  const test::AnalyticImuTrajectory traj;
  const ImuFactor f(MakePreintegration(traj, traj.bg + Vec3(0.003, -0.002, 0.001), traj.ba + Vec3(0.02, 0.01, -0.03)));
  NavState si = traj.State(kTi), sj = traj.State(kTj);
  si.T_W_B = si.T_W_B.Plus((Vec6() << 0.05, -0.02, 0.03, 0.04, -0.03, 0.02).finished());
  sj.T_W_B = sj.T_W_B.Plus((Vec6() << -0.03, 0.04, 0.01, -0.02, 0.05, 0.03).finished());
  si.v_W += Vec3(0.1, -0.05, 0.02);
  sj.v_W += Vec3(-0.04, 0.06, 0.03);
  si.bg += Vec3(0.004, 0.002, -0.003);
  si.ba += Vec3(-0.05, 0.03, 0.04);
  sj.bg += Vec3(0.001, -0.002, 0.001);
  sj.ba += Vec3(0.02, -0.01, 0.03);
  Blocks b0 = MakeBlocks(si, sj);

  Vec15 r0;
  Eigen::Matrix<double, 15, 7, Eigen::RowMajor> J0, J2;
  Eigen::Matrix<double, 15, 9, Eigen::RowMajor> J1, J3;
  double* jac[4] = {J0.data(), J1.data(), J2.data(), J3.data()};
  ASSERT_TRUE(f.Evaluate(b0.ptr().data(), r0.data(), jac));
  EXPECT_GT(r0.norm(), 1.0);  // not at the optimum

  const PoseManifold manifold;
  const int sizes[4] = {7, 9, 7, 9};
  const int tangent[4] = {6, 9, 6, 9};
  const Eigen::MatrixXd analytic[4] = {J0.leftCols<6>(), J1, J2.leftCols<6>(), J3};
  for (int k = 0; k < 4; ++k) {
    auto fk = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      Blocks b = b0;
      if (sizes[k] == 7) {
        double out[7];
        manifold.Plus(b0.ptr()[k], d.data(), out);
        std::copy(out, out + 7, b.ptr()[k]);
      } else {
        for (int e = 0; e < 9; ++e) b.ptr()[k][e] += d(e);
      }
      return EvalResidual(f, b);
    };
    const Eigen::MatrixXd Jn = test::NumericJacobian(fk, tangent[k], 1e-6);
    const double err = (analytic[k] - Jn).norm();
    EXPECT_LT(err, 1e-8 * Jn.norm()) << "block " << k << "\nanalytic\n" << analytic[k] << "\nnumeric\n" << Jn;
    EXPECT_GT(Jn.norm(), 1.0) << "block " << k;
    std::printf("IMU factor Jacobian block %d: relative error %.2e\n", k, err / Jn.norm());
  }
  EXPECT_TRUE(J0.col(6).isZero());
  EXPECT_TRUE(J2.col(6).isZero());

  // Evaluating only some Jacobians works and gives the same blocks.
  Eigen::Matrix<double, 15, 9, Eigen::RowMajor> J1b;
  double* partial[4] = {nullptr, J1b.data(), nullptr, nullptr};
  Vec15 r1;
  ASSERT_TRUE(f.Evaluate(b0.ptr().data(), r1.data(), partial));
  EXPECT_EQ(r1, r0);
  EXPECT_EQ(J1b, J1);
}

// One factor, state i fixed: Ceres must recover pose_j and speedbias_j (15 residuals,
// 15 unknowns) from a perturbed start.
TEST(ImuFactor, CeresRecoversStateJ) {
  const test::AnalyticImuTrajectory traj;
  auto pre = MakePreintegration(traj, traj.bg, traj.ba);
  const NavState si = traj.State(kTi), sj = traj.State(kTj);
  NavState start = sj;
  start.T_W_B = sj.T_W_B.Plus((Vec6() << 0.3, -0.2, 0.1, 0.1, -0.15, 0.2).finished());
  start.v_W += Vec3(0.5, -0.3, 0.2);
  start.bg += Vec3(0.01, 0.01, -0.01);
  start.ba += Vec3(0.1, -0.1, 0.05);
  Blocks b = MakeBlocks(si, start);

  ceres::Problem problem;
  problem.AddResidualBlock(new ImuFactor(pre), nullptr, b.pose_i, b.sb_i, b.pose_j, b.sb_j);
  problem.SetManifold(b.pose_i, new PoseManifold);
  problem.SetManifold(b.pose_j, new PoseManifold);
  problem.SetParameterBlockConstant(b.pose_i);
  problem.SetParameterBlockConstant(b.sb_i);
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.num_threads = 1;
  opt.max_num_iterations = 50;
  opt.function_tolerance = 1e-14;
  opt.gradient_tolerance = 1e-14;
  opt.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  EXPECT_LT(summary.final_cost, 1e-2) << summary.BriefReport();
  const SE3 Tj = PoseFromBlock(b.pose_j);
  EXPECT_LT((Tj.t() - sj.T_W_B.t()).norm(), 1e-5);
  EXPECT_LT(so3::Log(Quat(Tj.so3().conjugate() * sj.T_W_B.so3())).norm(), 1e-5);
  Eigen::Map<const Vec9> sb(b.sb_j);
  EXPECT_LT((sb.segment<3>(0) - sj.v_W).norm(), 1e-5);
  EXPECT_LT((sb.segment<3>(3) - sj.bg).norm(), 1e-9);
  EXPECT_LT((sb.segment<3>(6) - sj.ba).norm(), 1e-9);
}

// Known poses, unknown velocities and biases over a chain of 4 keyframes: solving, then
// repropagating where the bias moved beyond the threshold and solving again (the loop an
// estimator runs) recovers the true biases and velocities from zero-bias linearization.
TEST(ImuFactor, ChainRecoversBiasesWithRepropagation) {
  const test::AnalyticImuTrajectory traj;
  const Timestamp t[4] = {kTi, kTi + 500'000'000, kTi + 1'000'000'000, kTi + 1'500'000'000};
  std::vector<std::shared_ptr<imu::Preintegration>> pre;
  for (int k = 0; k < 3; ++k) {
    pre.push_back(std::make_shared<imu::Preintegration>(Vec3::Zero(), Vec3::Zero(), ImuNoise{}));
    pre.back()->Add(traj.Samples(t[k], t[k + 1], kStep));
  }
  double pose[4][7], sb[4][9];
  for (int k = 0; k < 4; ++k) {
    PoseToBlock(traj.State(t[k]).T_W_B, pose[k]);
    Eigen::Map<Vec9>(sb[k]).setZero();
  }
  ceres::Problem problem;
  for (int k = 0; k < 3; ++k)
    problem.AddResidualBlock(new ImuFactor(pre[k]), nullptr, pose[k], sb[k], pose[k + 1], sb[k + 1]);
  for (int k = 0; k < 4; ++k) {
    problem.SetManifold(pose[k], new PoseManifold);
    problem.SetParameterBlockConstant(pose[k]);
  }
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.num_threads = 1;
  opt.max_num_iterations = 30;
  int repropagations = 0;
  for (int round = 0; round < 4; ++round) {
    ceres::Solver::Summary summary;
    ceres::Solve(opt, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    bool changed = false;
    for (int k = 0; k < 3; ++k) {
      Eigen::Map<const Vec9> b(sb[k]);
      if (pre[k]->NeedsRepropagation(b.segment<3>(3), b.segment<3>(6))) {
        pre[k]->Repropagate(b.segment<3>(3), b.segment<3>(6));
        changed = true;
        ++repropagations;
      }
    }
    if (!changed) break;
  }
  EXPECT_GE(repropagations, 3);  // the true gyro bias is beyond the 0.01 rad/s threshold
  for (int k = 0; k < 4; ++k) {
    Eigen::Map<const Vec9> b(sb[k]);
    const NavState truth = traj.State(t[k]);
    EXPECT_LT((b.segment<3>(0) - truth.v_W).norm(), 5e-5) << k;
    EXPECT_LT((b.segment<3>(3) - traj.bg).norm(), 5e-6) << k;
    EXPECT_LT((b.segment<3>(6) - traj.ba).norm(), 5e-5) << k;
    std::printf("chain keyframe %d: |dv| %.2e m/s, |dbg| %.2e rad/s, |dba| %.2e m/s^2\n", k,
                (b.segment<3>(0) - truth.v_W).norm(), (b.segment<3>(3) - traj.bg).norm(),
                (b.segment<3>(6) - traj.ba).norm());
  }
  std::printf("chain: %d repropagations\n", repropagations);
}

// After Repropagate the factor (holding the same object) sees the new linearization.
TEST(ImuFactor, SeesRepropagation) {
  const test::AnalyticImuTrajectory traj;
  auto pre = MakePreintegration(traj, Vec3::Zero(), Vec3::Zero());
  const ImuFactor f(pre);
  Blocks b = MakeBlocks(traj.State(kTi), traj.State(kTj));
  const double before = EvalResidual(f, b).norm();
  ASSERT_TRUE(pre->NeedsRepropagation(traj.bg, traj.ba));
  pre->Repropagate(traj.bg, traj.ba);
  const double after = EvalResidual(f, b).norm();
  EXPECT_LT(after, 0.1);
  EXPECT_LT(after, before);
  EXPECT_THROW(ImuFactor(nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace dkvins::backend
