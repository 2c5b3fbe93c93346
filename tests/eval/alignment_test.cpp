#include "eval/alignment.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "eval/metrics.h"
#include "test_trajectories.h"

namespace dkvins::eval {
namespace {

// est = T_true^-1 applied to gt (and scaled by 1/s): alignment must recover T_true and s.
Trajectory Distort(const Trajectory& gt, const SE3& T, double s) {
  Trajectory est;
  const SE3 Ti = T.Inverse();
  for (const auto& p : gt) {
    const SE3 q = Ti * p.T_W_B;
    est.push_back({p.t, SE3(q.so3(), Vec3(q.t() / s))});
  }
  return est;
}

const SE3 kTrue(so3::ExpQuat(Vec3(0.3, -0.5, 1.2)), Vec3(4.0, -2.0, 1.5));

TEST(Umeyama, RecoversRigidTransformAndGivesZeroAte) {
  const Trajectory gt = test::Lissajous(200);
  const Trajectory est = Distort(gt, kTrue, 1.0);
  EvalOptions opt;
  opt.alignment = Alignment::kSE3;
  const AteResult r = ComputeAte(est, gt, opt);
  EXPECT_EQ(r.stats.count, 200);
  EXPECT_LT(r.stats.max, 1e-9);
  EXPECT_LT(r.matched.alignment.T.so3().angularDistance(kTrue.so3()), 1e-10);
  EXPECT_LT((r.matched.alignment.T.t() - kTrue.t()).norm(), 1e-9);
  EXPECT_EQ(r.matched.alignment.scale, 1.0);
  // The aligned orientations coincide too (poses are left-multiplied, as evo does).
  for (size_t i = 0; i < gt.size(); i += 37)
    EXPECT_LT(r.matched.est[i].T_W_B.so3().angularDistance(gt[i].T_W_B.so3()), 1e-9);
}

TEST(Umeyama, Sim3RecoversScale) {
  const Trajectory gt = test::Lissajous(150);
  const double s = 2.5;
  const Trajectory est = Distort(gt, kTrue, s);
  EvalOptions opt;
  opt.alignment = Alignment::kSim3;
  const AteResult r = ComputeAte(est, gt, opt);
  EXPECT_NEAR(r.matched.alignment.scale, s, 1e-10);
  EXPECT_LT(r.stats.max, 1e-9);
  EXPECT_LT((r.matched.alignment.T.t() - kTrue.t()).norm(), 1e-9);
  // SE(3) alone cannot absorb the scale.
  opt.alignment = Alignment::kSE3;
  EXPECT_GT(ComputeAte(est, gt, opt).stats.rmse, 0.1);
}

TEST(Umeyama, HandlesReflectionCaseAndRejectsTooFewPoints) {
  // A planar point set mirrored: the best proper rotation, never a reflection.
  std::vector<Vec3> src = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0.01)};
  std::vector<Vec3> dst;
  for (const auto& p : src) dst.push_back(Vec3(p.x(), p.y(), -p.z()));
  const AlignResult r = Umeyama(src, dst, false);
  EXPECT_NEAR(r.T.R().determinant(), 1.0, 1e-12);
  EXPECT_THROW(Umeyama({Vec3(0, 0, 0), Vec3(1, 0, 0)}, {Vec3(0, 0, 0), Vec3(1, 0, 0)}, false), DataError);
  EXPECT_THROW(Umeyama(std::vector<Vec3>(3, Vec3(1, 1, 1)), std::vector<Vec3>(3, Vec3(0, 0, 0)), true), DataError);
}

TEST(PositionYaw, RecoversYawAndTranslationOnly) {
  const Trajectory gt = test::Lissajous(120);
  const SE3 T(so3::ExpQuat(Vec3(0, 0, 2.0)), Vec3(1.0, 2.0, -0.5));
  const Trajectory est = Distort(gt, T, 1.0);
  EvalOptions opt;
  opt.alignment = Alignment::kPosYaw;
  const AteResult r = ComputeAte(est, gt, opt);
  EXPECT_LT(r.stats.max, 1e-9);
  EXPECT_LT(r.matched.alignment.T.so3().angularDistance(T.so3()), 1e-10);
  EXPECT_LT((r.matched.alignment.T.t() - T.t()).norm(), 1e-9);
  // A roll/pitch offset is not removed by position+yaw but is by SE(3).
  const Trajectory tilted = Distort(gt, SE3(so3::ExpQuat(Vec3(0.2, 0, 0)), Vec3::Zero()), 1.0);
  EXPECT_GT(ComputeAte(tilted, gt, opt).stats.rmse, 0.01);
  opt.alignment = Alignment::kSE3;
  EXPECT_LT(ComputeAte(tilted, gt, opt).stats.rmse, 1e-9);
}

TEST(Ate, ConstantOffsetWithoutAlignment) {
  const Trajectory gt = test::Lissajous(80);
  Trajectory est = gt;
  for (auto& p : est) p.T_W_B.t() += Vec3(0.3, -0.4, 0.0);  // |offset| = 0.5
  EvalOptions opt;
  opt.alignment = Alignment::kNone;
  const AteResult r = ComputeAte(est, gt, opt);
  EXPECT_NEAR(r.stats.rmse, 0.5, 1e-12);
  EXPECT_NEAR(r.stats.mean, 0.5, 1e-12);
  EXPECT_NEAR(r.stats.median, 0.5, 1e-12);
  EXPECT_NEAR(r.stats.std, 0.0, 1e-12);
  EXPECT_NEAR(r.stats.min, 0.5, 1e-12);
  EXPECT_NEAR(r.stats.max, 0.5, 1e-12);
  EXPECT_NEAR(r.stats.sse, 80 * 0.25, 1e-10);
  // The same offset is removed by any alignment.
  opt.alignment = Alignment::kPosYaw;
  EXPECT_LT(ComputeAte(est, gt, opt).stats.max, 1e-9);
}

TEST(AlignmentNames, ParseAndPrint) {
  for (Alignment a : {Alignment::kNone, Alignment::kSE3, Alignment::kSim3, Alignment::kPosYaw})
    EXPECT_EQ(ParseAlignment(ToString(a)), a);
  EXPECT_THROW(ParseAlignment("se2"), ConfigError);
}

}  // namespace
}  // namespace dkvins::eval
