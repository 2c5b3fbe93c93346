#include "backend/reprojection_factors.h"

#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "backend/parameter_blocks.h"
#include "core/pose_manifold.h"
#include "core/error.h"
#include "core/lie.h"
#include "support/numeric_diff.h"

namespace dkvins::backend {
namespace {

using test::NumericJacobian;
using Block = std::vector<double>;

constexpr double kSqrtInfo = 460.0 / 1.5;

// A random but realistic stereo-inertial configuration: two body poses ~0.5 m / ~0.2 rad
// apart, EuRoC-like camera extrinsics (camera looking forward, 11 cm stereo baseline), a
// landmark 1.5..12 m in front of the anchor camera and visible from the target camera.
struct Scene {
  SE3 T_W_Bi, T_W_Bj, T_B_C0, T_B_C1;
  Vec2 xy_i;
  double rho = 0;
};

SE3 RandomPose(std::mt19937& rng, double trans_sigma, double rot_sigma) {
  std::normal_distribution<double> n(0.0, 1.0);
  return SE3(so3::ExpQuat(rot_sigma * Vec3(n(rng), n(rng), n(rng))),
             trans_sigma * Vec3(n(rng), n(rng), n(rng)));
}

Vec3 PointInCamera(const Scene& s, const SE3& T_W_B, const SE3& T_B_C) {
  const Vec3 p_C0 = Vec3(s.xy_i.x(), s.xy_i.y(), 1.0) / s.rho;
  const Vec3 p_W = s.T_W_Bi * (s.T_B_C0 * p_C0);
  return (T_W_B * T_B_C).Inverse() * p_W;
}

Scene RandomScene(std::mt19937& rng) {
  std::uniform_real_distribution<double> uxy(-0.5, 0.5), udepth(1.5, 12.0);
  // Camera z forward = body x; small random deviations around it.
  const Mat3 R_B_C = (Mat3() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  Scene s;
  for (;;) {
    s.T_W_Bi = RandomPose(rng, 2.0, 1.0);
    s.T_W_Bj = s.T_W_Bi * RandomPose(rng, 0.3, 0.1);
    s.T_B_C0 = SE3(R_B_C, Vec3(0.05, -0.05, 0.02)) * RandomPose(rng, 0.01, 0.02);
    s.T_B_C1 = s.T_B_C0 * SE3(so3::ExpQuat(Vec3(0.003, -0.002, 0.001)), Vec3(0.11, 0.001, -0.002));
    s.xy_i = Vec2(uxy(rng), uxy(rng));
    s.rho = 1.0 / udepth(rng);
    if (PointInCamera(s, s.T_W_Bj, s.T_B_C0).z() > 0.5 && PointInCamera(s, s.T_W_Bj, s.T_B_C1).z() > 0.5 &&
        PointInCamera(s, s.T_W_Bi, s.T_B_C1).z() > 0.5)
      return s;
  }
}

Vec2 Normalized(const Vec3& p) { return p.head<2>() / p.z(); }

Block ToBlock(const SE3& T) {
  Block b(7);
  PoseToBlock(T, b.data());
  return b;
}

Eigen::VectorXd EvaluateResidual(const ceres::CostFunction& f, const std::vector<Block>& blocks) {
  std::vector<const double*> ptrs;
  for (const Block& b : blocks) ptrs.push_back(b.data());
  Eigen::VectorXd r(f.num_residuals());
  EXPECT_TRUE(f.Evaluate(ptrs.data(), r.data(), nullptr));
  return r;
}

// Checks every Jacobian block against central differences: pose-like (7) blocks through
// PoseManifold::Plus on the tangent (7th column must be zero), scalars by plain perturbation.
void CheckJacobians(const ceres::CostFunction& f, const std::vector<Block>& blocks, double tol) {
  const int m = f.num_residuals();
  std::vector<const double*> ptrs;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J;
  std::vector<double*> jptrs;
  for (const Block& b : blocks) {
    ptrs.push_back(b.data());
    J.emplace_back(m, static_cast<int>(b.size()));
  }
  for (auto& j : J) jptrs.push_back(j.data());
  Eigen::VectorXd r(m);
  ASSERT_TRUE(f.Evaluate(ptrs.data(), r.data(), jptrs.data()));
  PoseManifold manifold;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const bool pose = blocks[k].size() == 7;
    const int dim = pose ? 6 : static_cast<int>(blocks[k].size());
    auto fun = [&](const Eigen::VectorXd& d) {
      std::vector<Block> moved = blocks;
      if (pose) {
        manifold.Plus(blocks[k].data(), d.data(), moved[k].data());
      } else {
        for (int i = 0; i < dim; ++i) moved[k][i] += d(i);
      }
      return EvaluateResidual(f, moved);
    };
    const double eps = pose ? 1e-6 : 1e-7 * std::max(1.0, std::abs(blocks[k][0]));
    const Eigen::MatrixXd Jn = NumericJacobian(fun, dim, eps);
    const Eigen::MatrixXd Ja = J[k].leftCols(dim);
    EXPECT_LT((Ja - Jn).norm(), tol * std::max(1.0, Jn.norm())) << "block " << k << "\nanalytic\n"
                                                                   << Ja << "\nnumeric\n"
                                                                   << Jn;
    if (pose) {
      EXPECT_EQ(J[k].col(6).norm(), 0.0) << "7th column of block " << k;
    }
  }
}

TEST(ReprojectionNoise, DefaultsAndCheck) {
  ReprojectionNoise n;
  EXPECT_EQ(n.Check(), "");
  EXPECT_DOUBLE_EQ(n.SqrtInformation(), 460.0 / 1.5);
  n.sigma_px = 0;
  EXPECT_NE(n.Check().find("sigma_px"), std::string::npos);
  EXPECT_THROW(n.SqrtInformation(), ConfigError);
  n = ReprojectionNoise{};
  n.focal_px = -3;
  EXPECT_NE(n.Check().find("focal_px"), std::string::npos);
}

TEST(ProjectionTwoFrameOneCam, ZeroResidualAndJacobians) {
  std::mt19937 rng(11);
  for (int seed = 0; seed < 20; ++seed) {
    const Scene s = RandomScene(rng);
    const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0));
    ProjectionTwoFrameOneCamFactor f(s.xy_i, xy_j, kSqrtInfo);
    std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}};
    EXPECT_LT(EvaluateResidual(f, blocks).norm(), 1e-9);
    CheckJacobians(f, blocks, 1e-6);
    // Away from the exact observation the Jacobians must still match.
    ProjectionTwoFrameOneCamFactor g(s.xy_i, xy_j + Vec2(0.01, -0.02), kSqrtInfo);
    EXPECT_GT(EvaluateResidual(g, blocks).norm(), 1.0);
    CheckJacobians(g, blocks, 1e-6);
  }
}

TEST(ProjectionTwoFrameTwoCam, ZeroResidualAndJacobians) {
  std::mt19937 rng(12);
  for (int seed = 0; seed < 20; ++seed) {
    const Scene s = RandomScene(rng);
    const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C1));
    ProjectionTwoFrameTwoCamFactor f(s.xy_i, xy_j, kSqrtInfo);
    std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), ToBlock(s.T_B_C1),
                                 {s.rho}};
    EXPECT_LT(EvaluateResidual(f, blocks).norm(), 1e-9);
    CheckJacobians(f, blocks, 1e-6);
  }
}

TEST(ProjectionOneFrameTwoCam, ZeroResidualAndJacobians) {
  std::mt19937 rng(13);
  for (int seed = 0; seed < 20; ++seed) {
    const Scene s = RandomScene(rng);
    const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bi, s.T_B_C1));
    ProjectionOneFrameTwoCamFactor f(s.xy_i, xy_j, kSqrtInfo);
    std::vector<Block> blocks = {ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}};
    EXPECT_LT(EvaluateResidual(f, blocks).norm(), 1e-9);
    CheckJacobians(f, blocks, 1e-6);
    // Pose-independence: the same factor through the two-frame two-cam one with pose_i == pose_j.
    ProjectionTwoFrameTwoCamFactor g(s.xy_i, xy_j, kSqrtInfo);
    const std::vector<Block> gb = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bi), ToBlock(s.T_B_C0), ToBlock(s.T_B_C1),
                                   {s.rho}};
    EXPECT_LT((EvaluateResidual(g, gb) - EvaluateResidual(f, blocks)).norm(), 1e-9);
  }
}

TEST(ProjectionTwoFrameOneCam, ResidualIsWhitenedPixelError) {
  // One pixel of error in the target image is 1/sigma after whitening.
  std::mt19937 rng(3);
  const Scene s = RandomScene(rng);
  const double f_px = 460.0;
  const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)) + Vec2(1.0 / f_px, 0.0);
  ReprojectionNoise noise;
  ProjectionTwoFrameOneCamFactor fac(s.xy_i, xy_j, noise.SqrtInformation());
  const Eigen::VectorXd r =
      EvaluateResidual(fac, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}});
  EXPECT_NEAR(r(0), -1.0 / 1.5, 1e-9);
  EXPECT_NEAR(r(1), 0.0, 1e-9);
}

// A fisheye observation's W (observation_whitening.h) is a full 2x2 matrix: the residual is
// W (xy_pred - xy_j) and every Jacobian, the time offset's included, carries W.
Mat2 RandomSqrtInformation(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-60.0, 60.0);
  Mat2 W;
  W << 120.0 + u(rng), u(rng), u(rng), 90.0 + u(rng);
  return W;
}

TEST(ProjectionFactors, FullSqrtInformationResidualAndJacobiansMatchNumeric) {
  std::mt19937 rng(31);
  for (int seed = 0; seed < 20; ++seed) {
    const Scene s = RandomScene(rng);
    const Mat2 W = RandomSqrtInformation(rng);
    const Vec2 d(0.004, -0.003);  // away from the exact observation
    const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)) + d;
    ProjectionTwoFrameOneCamFactor a(s.xy_i, xy_j, W);
    const std::vector<Block> ab = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}};
    EXPECT_LT((EvaluateResidual(a, ab) - W * (-d)).norm(), 1e-9);
    CheckJacobians(a, ab, 1e-6);
    ProjectionTwoFrameTwoCamFactor b(s.xy_i, Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C1)) + d, W);
    CheckJacobians(b, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}}, 1e-6);
    ProjectionOneFrameTwoCamFactor c(s.xy_i, Normalized(PointInCamera(s, s.T_W_Bi, s.T_B_C1)) + d, W);
    CheckJacobians(c, {ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}}, 1e-6);
  }
}

TEST(ProjectionFactors, ScalarSqrtInformationIsTheIsotropicMatrix) {
  std::mt19937 rng(32);
  const Scene s = RandomScene(rng);
  const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)) + Vec2(0.01, 0.02);
  const std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}};
  const Eigen::VectorXd r_scalar = EvaluateResidual(ProjectionTwoFrameOneCamFactor(s.xy_i, xy_j, kSqrtInfo), blocks);
  const Eigen::VectorXd r_matrix =
      EvaluateResidual(ProjectionTwoFrameOneCamFactor(s.xy_i, xy_j, Mat2(kSqrtInfo * Mat2::Identity())), blocks);
  EXPECT_EQ(r_scalar, r_matrix);  // bit for bit: pinhole runs are unchanged by the matrix form
}

TEST(ProjectionTwoFrameOneCam, FiniteAtInfinityAndBehindCamera) {
  std::mt19937 rng(5);
  const Scene s = RandomScene(rng);
  const Vec2 xy_j = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0));
  ProjectionTwoFrameOneCamFactor f(s.xy_i, xy_j, kSqrtInfo);
  // rho = 0: a point at infinity is a valid direction with finite residual and Jacobians.
  std::vector<Block> inf_blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {0.0}};
  EXPECT_TRUE(EvaluateResidual(f, inf_blocks).allFinite());
  CheckJacobians(f, inf_blocks, 1e-6);
  // Negative inverse depth, a point at the target camera centre, and one behind it.
  const Vec3 c_j = (s.T_W_Bj * s.T_B_C0).t();
  const SE3 T_W_Ci = s.T_W_Bi * s.T_B_C0;
  const Vec3 dir_Ci = T_W_Ci.Inverse() * c_j;  // target camera centre seen from anchor camera
  std::vector<std::pair<Vec2, double>> bad = {{s.xy_i, -s.rho}, {s.xy_i, -1e-9}};
  if (dir_Ci.z() > 0) bad.push_back({dir_Ci.head<2>() / dir_Ci.z(), 1.0 / dir_Ci.z()});
  // Behind the target camera: pick a far point straight behind it.
  const Vec3 behind_W = c_j - 5.0 * (s.T_W_Bj * s.T_B_C0).R().col(2);
  const Vec3 behind_Ci = T_W_Ci.Inverse() * behind_W;
  if (behind_Ci.z() > 0) bad.push_back({behind_Ci.head<2>() / behind_Ci.z(), 1.0 / behind_Ci.z()});
  EXPECT_GE(bad.size(), 3u);
  for (const auto& [xy, rho] : bad) {
    ProjectionTwoFrameOneCamFactor g(xy, xy_j, kSqrtInfo);
    std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {rho}};
    std::vector<const double*> ptrs;
    for (const Block& b : blocks) ptrs.push_back(b.data());
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> J0, J1, J2;
    Eigen::Vector2d J3;
    double* jac[4] = {J0.data(), J1.data(), J2.data(), J3.data()};
    Eigen::Vector2d r;
    ASSERT_TRUE(g.Evaluate(ptrs.data(), r.data(), jac));
    EXPECT_TRUE(r.allFinite()) << "rho " << rho;
    EXPECT_TRUE(J0.allFinite() && J1.allFinite() && J2.allFinite() && J3.allFinite());
    EXPECT_EQ(J0.norm() + J1.norm() + J2.norm() + J3.norm(), 0.0) << "invalid point must not pull";
    if (rho > 0) {
      EXPECT_LE(FeatureDepthInTarget(blocks[0].data(), blocks[1].data(), blocks[2].data(), blocks[2].data(), rho, xy),
                1e-6)
          << "rho " << rho;
    }
  }
  EXPECT_NEAR(FeatureDepthInTarget(inf_blocks[0].data(), inf_blocks[1].data(), inf_blocks[2].data(),
                                   inf_blocks[2].data(), s.rho, s.xy_i),
              PointInCamera(s, s.T_W_Bj, s.T_B_C0).z(), 1e-9);
}

// Time offset (Qin & Shen 2018): observations moving at a random image-plane velocity, frames
// added with their own td_frame, td anywhere within +-30 ms.
TimedObservation RandomTimed(std::mt19937& rng, const Vec2& xy) {
  std::normal_distribution<double> vel(0.0, 0.5), td(0.0, 0.01);
  return TimedObservation{xy, Vec2(vel(rng), vel(rng)), td(rng)};
}

TEST(ProjectionTdFactors, JacobiansMatchNumericIncludingTheTimeOffset) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> utd(-0.03, 0.03);
  for (int seed = 0; seed < 20; ++seed) {
    const Scene s = RandomScene(rng);
    const TimedObservation i = RandomTimed(rng, s.xy_i);
    const Block td = {utd(rng)};
    const TimedObservation j0 = RandomTimed(rng, Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)));
    const TimedObservation j1 = RandomTimed(rng, Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C1)));
    const TimedObservation i1 = RandomTimed(rng, Normalized(PointInCamera(s, s.T_W_Bi, s.T_B_C1)));
    ProjectionTwoFrameOneCamTdFactor a(i, j0, kSqrtInfo);
    CheckJacobians(a, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}, td}, 1e-6);
    ProjectionTwoFrameTwoCamTdFactor b(i, j1, kSqrtInfo);
    CheckJacobians(b, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}, td},
                   1e-6);
    ProjectionOneFrameTwoCamTdFactor c(i, i1, kSqrtInfo);
    CheckJacobians(c, {ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}, td}, 1e-6);
    // A full W (fisheye observation): d r / d td carries it at both ends.
    const Mat2 W = RandomSqrtInformation(rng);
    ProjectionTwoFrameOneCamTdFactor aw(i, j0, W);
    CheckJacobians(aw, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}, td}, 1e-6);
    ProjectionTwoFrameTwoCamTdFactor bw(i, j1, W);
    CheckJacobians(bw, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}, td},
                   1e-6);
    ProjectionOneFrameTwoCamTdFactor cw(i, i1, W);
    CheckJacobians(cw, {ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}, td}, 1e-6);
  }
}

// The factors compute only the derivatives of the blocks whose Jacobians are asked for (a window
// with fixed extrinsics asks for none of theirs): each block alone, and every block but one, must
// give exactly the columns that asking for all of them gives.
void CheckSubsetsOfJacobiansEqualTheFullRequest(const ceres::CostFunction& f, const std::vector<Block>& blocks) {
  const int m = f.num_residuals();
  const size_t n = blocks.size();
  std::vector<const double*> ptrs;
  for (const Block& b : blocks) ptrs.push_back(b.data());
  auto evaluate = [&](const std::vector<bool>& asked, std::vector<Eigen::MatrixXd>* J, Eigen::VectorXd* r) {
    J->assign(n, Eigen::MatrixXd());
    std::vector<double*> jptrs(n, nullptr);
    for (size_t k = 0; k < n; ++k) {
      (*J)[k] = Eigen::MatrixXd::Constant(m, static_cast<int>(blocks[k].size()), -7.0);
      if (asked[k]) jptrs[k] = (*J)[k].data();
    }
    r->resize(m);
    ASSERT_TRUE(f.Evaluate(ptrs.data(), r->data(), jptrs.data()));
  };
  std::vector<Eigen::MatrixXd> all;
  Eigen::VectorXd r_all;
  evaluate(std::vector<bool>(n, true), &all, &r_all);
  for (size_t k = 0; k < n; ++k) {
    for (const bool only : {true, false}) {
      std::vector<bool> asked(n, !only);
      asked[k] = only;
      std::vector<Eigen::MatrixXd> some;
      Eigen::VectorXd r;
      evaluate(asked, &some, &r);
      EXPECT_EQ(r, r_all);
      for (size_t b = 0; b < n; ++b) {
        if (!asked[b]) continue;
        EXPECT_EQ(some[b], all[b]) << "block " << b << (only ? " asked alone" : " asked without block ") << k;
      }
    }
  }
}

TEST(ProjectionFactors, AskingForSomeJacobiansGivesTheSameValuesAsAskingForAll) {
  std::mt19937 rng(31);
  for (int seed = 0; seed < 5; ++seed) {
    const Scene s = RandomScene(rng);
    const Vec2 xy_j0 = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)) + Vec2(0.003, -0.002);
    const Vec2 xy_j1 = Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C1)) + Vec2(-0.001, 0.002);
    const Vec2 xy_i1 = Normalized(PointInCamera(s, s.T_W_Bi, s.T_B_C1)) + Vec2(0.002, 0.001);
    const Block pi = ToBlock(s.T_W_Bi), pj = ToBlock(s.T_W_Bj), c0 = ToBlock(s.T_B_C0), c1 = ToBlock(s.T_B_C1);
    CheckSubsetsOfJacobiansEqualTheFullRequest(ProjectionTwoFrameOneCamFactor(s.xy_i, xy_j0, kSqrtInfo),
                                              {pi, pj, c0, {s.rho}});
    CheckSubsetsOfJacobiansEqualTheFullRequest(ProjectionTwoFrameTwoCamFactor(s.xy_i, xy_j1, kSqrtInfo),
                                              {pi, pj, c0, c1, {s.rho}});
    CheckSubsetsOfJacobiansEqualTheFullRequest(ProjectionOneFrameTwoCamFactor(s.xy_i, xy_i1, kSqrtInfo),
                                              {c0, c1, {s.rho}});
    const TimedObservation i = RandomTimed(rng, s.xy_i);
    const Block td = {0.004};
    CheckSubsetsOfJacobiansEqualTheFullRequest(ProjectionTwoFrameTwoCamTdFactor(i, RandomTimed(rng, xy_j1), kSqrtInfo),
                                              {pi, pj, c0, c1, {s.rho}, td});
    CheckSubsetsOfJacobiansEqualTheFullRequest(ProjectionTwoFrameOneCamTdFactor(i, RandomTimed(rng, xy_j0), kSqrtInfo),
                                              {pi, pj, c0, {s.rho}, td});
  }
}

TEST(ProjectionTdFactors, AtTheFramesOwnOffsetTheyEqualThePlainFactors) {
  std::mt19937 rng(22);
  for (int seed = 0; seed < 10; ++seed) {
    const Scene s = RandomScene(rng);
    TimedObservation i = RandomTimed(rng, s.xy_i), j = RandomTimed(rng, Vec2(0.1, -0.2));
    j.td_frame = i.td_frame;  // both frames added with the same estimate: no correction at td = td_frame
    ProjectionTwoFrameOneCamTdFactor f(i, j, kSqrtInfo);
    ProjectionTwoFrameOneCamFactor g(i.xy, j.xy, kSqrtInfo);
    const std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}};
    std::vector<Block> with_td = blocks;
    with_td.push_back({i.td_frame});
    EXPECT_LT((EvaluateResidual(f, with_td) - EvaluateResidual(g, blocks)).norm(), 1e-12);
  }
}

TEST(ProjectionTdFactors, TheTrueOffsetCancelsTheImageLag) {
  // The image was taken td_true - td_frame later than the states' time: the features moved on by
  // vel * (td_true - td_frame). At td = td_true the residual vanishes; at td_frame it does not.
  std::mt19937 rng(23);
  const double td_true = 0.02;
  for (int seed = 0; seed < 10; ++seed) {
    const Scene s = RandomScene(rng);
    TimedObservation i = RandomTimed(rng, s.xy_i), j = RandomTimed(rng, Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)));
    i.td_frame = 0.0;
    j.td_frame = -0.005;
    i.xy += (td_true - i.td_frame) * i.vel;
    j.xy += (td_true - j.td_frame) * j.vel;
    ProjectionTwoFrameOneCamTdFactor f(i, j, kSqrtInfo);
    std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}, {td_true}};
    EXPECT_LT(EvaluateResidual(f, blocks).norm(), 1e-9);
    blocks.back() = {0.0};
    EXPECT_GT(EvaluateResidual(f, blocks).norm(), 0.1);
  }
}

// Rolling shutter: every observation carries its move from its row's exposure time to the stamp
// (row_shift = -row_dt * vel, row_dt up to half a 14 ms readout either way); the td factors'
// Jacobians still match, td included.
TEST(ProjectionTdFactors, JacobiansMatchNumericWithRollingShutterRowShifts) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> utd(-0.03, 0.03), urow(-0.0072, 0.0072);
  auto rolling = [&](const Vec2& xy) {
    TimedObservation o = RandomTimed(rng, xy);
    o.row_shift = -urow(rng) * o.vel;
    return o;
  };
  for (int seed = 0; seed < 20; ++seed) {
    const Scene s = RandomScene(rng);
    const TimedObservation i = rolling(s.xy_i);
    const Block td = {utd(rng)};
    const TimedObservation j0 = rolling(Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)));
    const TimedObservation j1 = rolling(Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C1)));
    const TimedObservation i1 = rolling(Normalized(PointInCamera(s, s.T_W_Bi, s.T_B_C1)));
    ProjectionTwoFrameOneCamTdFactor a(i, j0, kSqrtInfo);
    CheckJacobians(a, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}, td}, 1e-6);
    ProjectionTwoFrameTwoCamTdFactor b(i, j1, kSqrtInfo);
    CheckJacobians(b, {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}, td},
                   1e-6);
    ProjectionOneFrameTwoCamTdFactor c(i, i1, kSqrtInfo);
    CheckJacobians(c, {ToBlock(s.T_B_C0), ToBlock(s.T_B_C1), {s.rho}, td}, 1e-6);
  }
}

TEST(ProjectionTdFactors, RowShiftsAndTheOffsetComposeToCancelTheImageLag) {
  // Each feature was exposed td_true - td_frame + row_dt after its state's time: at td = td_true
  // with the row shifts the residual vanishes; without them (a global-shutter model) it does not.
  // Velocities 0.5 normalized units / s (~230 px/s) and rows 3 ms apart.
  std::mt19937 rng(25);
  const double td_true = -0.01;
  for (int seed = 0; seed < 10; ++seed) {
    const Scene s = RandomScene(rng);
    TimedObservation i = RandomTimed(rng, s.xy_i), j = RandomTimed(rng, Normalized(PointInCamera(s, s.T_W_Bj, s.T_B_C0)));
    i.vel = Vec2(0.5, -0.3);
    j.vel = Vec2(-0.4, 0.5);
    const double row_dt_i = -0.002, row_dt_j = 0.001;
    i.row_shift = -row_dt_i * i.vel;
    j.row_shift = -row_dt_j * j.vel;
    i.xy += (td_true - i.td_frame + row_dt_i) * i.vel;
    j.xy += (td_true - j.td_frame + row_dt_j) * j.vel;
    std::vector<Block> blocks = {ToBlock(s.T_W_Bi), ToBlock(s.T_W_Bj), ToBlock(s.T_B_C0), {s.rho}, {td_true}};
    EXPECT_LT(EvaluateResidual(ProjectionTwoFrameOneCamTdFactor(i, j, kSqrtInfo), blocks).norm(), 1e-9);
    TimedObservation i_global = i, j_global = j;
    i_global.row_shift = j_global.row_shift = Vec2::Zero();
    EXPECT_GT(EvaluateResidual(ProjectionTwoFrameOneCamTdFactor(i_global, j_global, kSqrtInfo), blocks).norm(), 0.1);
  }
}

}  // namespace
}  // namespace dkvins::backend
