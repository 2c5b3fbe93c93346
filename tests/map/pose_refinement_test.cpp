// Keyframe pose refinement (pose_refinement.h) and the held-out frames' test-time pose fit
// (view_pose_fit.h): a perturbed view is pulled back to the pose its image was rendered from, the
// prior balances the photometric gradient where it should, and corrections interpolate in time.
#include "map/pose_refinement.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "map/rasterizer.h"
#include "map/trainer.h"
#include "map/view_pose_fit.h"

namespace dkvins::map {
namespace {

View TexturedView(double x_offset) {
  View v;
  v.pinhole = {60, 60, 31.5, 23.5, 64, 48};
  v.T_C_W = SE3(Quat::Identity(), Vec3(x_offset, 0, 0));
  return v;
}

// Small random blobs at two depths (so translation and rotation are not one ambiguity).
GaussianSet TexturedSet(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), c(0.1, 0.9);
  GaussianSet set;
  for (int i = 0; i < 300; ++i) {
    const double z = i % 2 ? 2.0 : 3.0;
    set.gaussians.push_back(MakeGaussian(Vec3(0.7 * z / 2 * u(rng), 0.55 * z / 2 * u(rng), z + 0.1 * u(rng)),
                                         0.025 * z / 2, 0.8, c(rng)));
  }
  return set;
}

// Mean pixel distance between the set's means projected at two poses (what a pose error costs).
double MeanReprojectionPx(const GaussianSet& set, const View& a, const SE3& T_C_W_b) {
  View b = a;
  b.T_C_W = T_C_W_b;
  double sum = 0;
  for (const Gaussian& g : set.gaussians) {
    const Splat2D sa = ProjectGaussian(g, a, RasterOptions{}), sb = ProjectGaussian(g, b, RasterOptions{});
    sum += (sa.uv - sb.uv).norm();
  }
  return sum / double(set.size());
}

SE3 Perturbed(const SE3& T_C_W) {
  Vec6 xi;
  xi << 0.02, -0.015, 0.03, 0.004, -0.006, 0.003;  // m, rad: 0.5-1 px at fx 60
  return SE3::Exp(xi) * T_C_W;
}

TrainOptions PoseOnlyOptions(int iterations) {
  TrainOptions o;
  o.iterations = iterations;
  o.densify_from = 100000;
  o.optimize_exposure = false;
  o.lr_colour = o.lr_opacity = o.lr_log_scale = o.lr_rotation = o.lr_mean_init = o.lr_mean_final = 0;  // map frozen
  o.pose.enabled = true;
  o.pose.start_iteration = 0;
  o.pose.lr_translation = 2e-3;
  o.pose.lr_rotation = 5e-4;
  o.raster.dilation = 0.1;
  return o;
}

TEST(MapPoseRefinement, TrainerPullsAPerturbedKeyframeBackToItsImage) {
  GaussianSet set = TexturedSet(1);
  std::vector<TrainingView> views;
  std::vector<SE3> truth;
  for (int i = 0; i < 2; ++i) {
    const View v = TexturedView(0.1 * i);
    truth.push_back(v.T_C_W);
    views.push_back({v, Render(set, v, PoseOnlyOptions(0).raster).image, 0});
  }
  views[1].view.T_C_W = Perturbed(truth[1]);
  View true_view = views[1].view;
  true_view.T_C_W = truth[1];
  const double before = MeanReprojectionPx(set, true_view, views[1].view.T_C_W);
  Trainer trainer(&set, &views, 1, 1.0, PoseOnlyOptions(200));
  trainer.Train();
  const double after = MeanReprojectionPx(set, true_view, trainer.TrainedPose(1));
  EXPECT_GT(before, 0.5);
  EXPECT_LT(after, 0.25 * before) << "reprojection error " << before << " px -> " << after << " px";
  // The unperturbed views stay where their images put them.
  EXPECT_LT(MeanReprojectionPx(set, views[0].view, trainer.TrainedPose(0)), 0.1);
}

TEST(MapPoseRefinement, TestTimeFitAlignsAHeldOutViewToTheFrozenMap) {
  const GaussianSet set = TexturedSet(2);
  const TrainOptions o = PoseOnlyOptions(0);
  const View truth = TexturedView(0.05);
  const Image target = Render(set, truth, o.raster).image;
  View start = truth;
  start.T_C_W = Perturbed(truth.T_C_W);
  const double before = MeanReprojectionPx(set, truth, start.T_C_W);
  const SE3 fitted = FitViewPose(set, start, target, Exposure{}, o, 100);
  const double after = MeanReprojectionPx(set, truth, fitted);
  EXPECT_LT(after, 0.25 * before) << "reprojection error " << before << " px -> " << after << " px";
  EXPECT_EQ((FitViewPose(set, start, target, Exposure{}, o, 0).t() - start.T_C_W.t()).norm(), 0.0);
  EXPECT_THROW(FitViewPose(set, start, target, Exposure{}, o, -1), ConfigError);
}

TEST(MapPoseRefinement, PriorBalancesAConstantGradientAtItsEquilibrium) {
  PoseRefineOptions o;
  o.prior_weight = 1.0;
  o.prior_translation_m = 0.02;
  o.prior_rotation_rad = 0.01;
  o.lr_translation = o.lr_rotation = 1e-4;
  o.final_lr_fraction = 1.0;
  PoseCorrections c(2, o);
  Vec6 g = Vec6::Zero();
  g[0] = 12.5;   // equilibrium rho_x = -g s_t^2 / w = -5 mm
  g[4] = -20.0;  // phi_y = +2 mrad
  for (int i = 0; i < 3000; ++i) c.Step(1, g, 0.0);
  EXPECT_NEAR(c.correction(1)[0], -0.005, 3e-4);
  EXPECT_NEAR(c.correction(1)[4], 0.002, 3e-4);
  EXPECT_NEAR(c.correction(1)[1], 0.0, 1e-12);
  EXPECT_EQ(c.correction(0), Vec6::Zero());  // the other view is untouched
  EXPECT_THROW(c.Step(2, g, 0.0), Error);
}

TEST(MapPoseRefinement, WorldCorrectionIsInterpolatedOnTheGeodesicAndHeldAtTheEnds) {
  const std::vector<Timestamp> times = {100, 200};
  Vec6 xa, xb;
  xa << 0.01, 0, 0, 0, 0, 0.02;
  xb << 0.03, 0.02, 0, 0, 0, 0.06;
  const std::vector<SE3> d = {SE3::Exp(xa), SE3::Exp(xb)};
  const SE3 mid = InterpolateWorldCorrection(times, d, 150);
  const SE3 expected = d[0] * SE3::Exp(0.5 * (d[0].Inverse() * d[1]).Log());
  EXPECT_LT((mid.t() - expected.t()).norm(), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.so3()).angle(), 0.04, 1e-9);  // rotations about one axis: the mean angle
  EXPECT_LT((InterpolateWorldCorrection(times, d, 50).t() - d[0].t()).norm(), 1e-15);
  EXPECT_LT((InterpolateWorldCorrection(times, d, 250).t() - d[1].t()).norm(), 1e-15);
  EXPECT_THROW(InterpolateWorldCorrection({}, {}, 0), Error);
  EXPECT_THROW(InterpolateWorldCorrection(times, {d[0]}, 0), Error);
}

TEST(MapPoseRefinement, BadOptionsAreRejectedByTheTrainer) {
  GaussianSet set = TexturedSet(3);
  std::vector<TrainingView> views;
  TrainOptions o = PoseOnlyOptions(1);
  o.pose.final_lr_fraction = 0;
  EXPECT_THROW(Trainer(&set, &views, 1, 1.0, o), ConfigError);
  o = PoseOnlyOptions(1);
  o.pose.prior_translation_m = -1;
  EXPECT_THROW(Trainer(&set, &views, 1, 1.0, o), ConfigError);
}

}  // namespace
}  // namespace dkvins::map
