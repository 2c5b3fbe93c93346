#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "eval/metrics.h"
#include "test_trajectories.h"

namespace dkvins::eval {
namespace {

// est_i = gt_i with its position drifting by i * d (orientations equal): every relative error
// between poses i and j is |(j - i) d|, whatever the rotations are.
Trajectory Drifting(const Trajectory& gt, const Vec3& d) {
  Trajectory est = gt;
  for (size_t i = 0; i < est.size(); ++i) est[i].T_W_B.t() += static_cast<double>(i) * d;
  return est;
}

TEST(Rpe, KnownDriftPerFrame) {
  const Trajectory gt = test::Lissajous(101);
  const Trajectory est = Drifting(gt, Vec3(0.01, 0.02, -0.02));  // |d| = 0.03
  EvalOptions opt;
  opt.alignment = Alignment::kNone;
  const EvalResult r = Evaluate(est, gt, opt);
  EXPECT_EQ(r.rpe.stats.count, 100);
  EXPECT_NEAR(r.rpe.stats.rmse, 0.03, 1e-12);
  EXPECT_NEAR(r.rpe.stats.min, 0.03, 1e-12);
  EXPECT_NEAR(r.rpe.stats.max, 0.03, 1e-12);
  // delta = 5 frames: pairs (0,5), (5,10), ..., (95,100) -> 20 pairs of 0.15.
  opt.rpe_delta = 5;
  const EvalResult r5 = Evaluate(est, gt, opt);
  EXPECT_EQ(r5.rpe.stats.count, 20);
  EXPECT_EQ(r5.rpe.pairs.front(), std::make_pair(0, 5));
  EXPECT_EQ(r5.rpe.pairs.back(), std::make_pair(95, 100));
  EXPECT_NEAR(r5.rpe.stats.mean, 0.15, 1e-12);
  EXPECT_NEAR(ComputeRpe(est, gt, opt).stats.mean, 0.15, 1e-12);
  // SE(3) alignment leaves relative errors unchanged.
  opt.alignment = Alignment::kSE3;
  EXPECT_NEAR(Evaluate(est, gt, opt).rpe.stats.mean, 0.15, 1e-9);
}

TEST(Rpe, MetreDeltaPairsFollowTheAccumulatedPath) {
  // Straight line, 0.25 m per pose: with delta 0.5 m the chosen poses are 2, 4, 6, ...
  // (pose 0 is not chosen: evo starts counting path from it).
  Trajectory gt;
  for (int i = 0; i < 11; ++i) gt.push_back({i * 50000000LL, SE3(Quat::Identity(), Vec3(0.25 * i, 0, 0))});
  const auto pairs = RpePairs(gt, 0.5, RpeUnit::kMeters);
  ASSERT_EQ(pairs.size(), 4u);
  EXPECT_EQ(pairs[0], std::make_pair(2, 4));
  EXPECT_EQ(pairs[3], std::make_pair(8, 10));
  const Trajectory est = Drifting(gt, Vec3(0, 0.01, 0));
  const auto e = RelativeTranslationErrors(est, gt, pairs);
  for (double v : e) EXPECT_NEAR(v, 0.02, 1e-12);
  EXPECT_TRUE(RpePairs(gt, 100.0, RpeUnit::kMeters).empty());
}

TEST(Rpe, OptionsAreChecked) {
  EvalOptions opt;
  EXPECT_EQ(opt.Check(), "");
  opt.rpe_delta = 1.5;
  EXPECT_NE(opt.Check(), "");
  opt.rpe_unit = RpeUnit::kMeters;
  EXPECT_EQ(opt.Check(), "");
  opt.max_diff_s = -1;
  EXPECT_NE(opt.Check(), "");
  EXPECT_THROW(Evaluate(test::Lissajous(5), test::Lissajous(5), opt), ConfigError);
  EXPECT_EQ(ParseRpeUnit("m"), RpeUnit::kMeters);
  EXPECT_THROW(ParseRpeUnit("s"), ConfigError);
}

}  // namespace
}  // namespace dkvins::eval
