// Optimization: isotropy regularizer gradient (finite differences), a perturbed set converging
// back to the rendered target, affine exposure recovered, view-dependent colour learnt by the SH
// bands, densification and pruning rules (the SH bands travel with clones and splits).
#include "map/trainer.h"

#include <random>

#include <gtest/gtest.h>

#include "map/rasterizer.h"

namespace dkvins::map {
namespace {

View TestView(double x_offset) {
  View v;
  v.pinhole = {40, 40, 23.5, 15.5, 48, 32};
  v.T_C_W = SE3(Quat::Identity(), Vec3(x_offset, 0, 0));
  return v;
}

GaussianSet GridSet(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.2, 0.9);
  GaussianSet set;
  for (int y = -2; y <= 2; ++y)
    for (int x = -3; x <= 3; ++x) set.gaussians.push_back(MakeGaussian(Vec3(0.17 * x, 0.15 * y, 2.0), 0.07, 0.8, u(rng)));
  return set;
}

TEST(MapTrainer, IsotropyGradientMatchesFiniteDifferences) {
  GaussianSet set = GridSet(1);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (auto& g : set.gaussians)
    for (int k = 0; k < 3; ++k) g.p[kLogScale + k] += u(rng);
  std::vector<GaussianGrad> grads(set.size(), GaussianGrad{});
  IsotropyLoss(set, 3.0, &grads);
  const double h = 1e-7;
  for (size_t i = 0; i < set.size(); i += 5)
    for (int k = 0; k < 3; ++k) {
      GaussianSet p = set, m = set;
      p.gaussians[i].p[kLogScale + k] += h;
      m.gaussians[i].p[kLogScale + k] -= h;
      const double numeric = (IsotropyLoss(p, 3.0, nullptr) - IsotropyLoss(m, 3.0, nullptr)) / (2 * h);
      EXPECT_NEAR(grads[i][kLogScale + k], numeric, 1e-6) << "Gaussian " << i << " axis " << k;
    }
}

TEST(MapTrainer, PerturbedSetConvergesTowardsTheTargetImages) {
  const GaussianSet truth = GridSet(3);
  std::vector<TrainingView> views;
  for (double x : {-0.1, 0.0, 0.1}) {
    const View v = TestView(x);
    views.push_back({v, Render(truth, v, RasterOptions{}).image, 0});
  }
  GaussianSet set = truth;
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  for (auto& g : set.gaussians) {
    g.p[kColour] = 0.5;
    for (int k = 0; k < 3; ++k) g.p[kMean + k] += 0.01 * n(rng);
  }
  auto psnr = [&] {
    double s = 0;
    for (const auto& v : views) s += Psnr(Render(set, v.view, RasterOptions{}).image, v.target);
    return s / views.size();
  };
  const double before = psnr();
  TrainOptions o;
  o.iterations = 150;
  o.densify_from = 1000;  // no densification here
  o.optimize_exposure = false;
  o.lr_colour = 0.02;
  Trainer trainer(&set, &views, 1, 1.0, o);
  trainer.Train();
  const double after = psnr();
  EXPECT_GT(after, before + 8.0) << "PSNR before " << before << " dB, after " << after << " dB";
}

TEST(MapTrainer, AffineExposureOfADarkerViewIsRecovered) {
  const GaussianSet truth = GridSet(5);
  std::vector<TrainingView> views;
  const Exposure darker{std::log(0.6), 0.05};
  for (int i = 0; i < 2; ++i) {
    const View v = TestView(0.05 * i);
    const Image img = Render(truth, v, RasterOptions{}).image;
    views.push_back({v, i == 1 ? ApplyExposure(img, darker) : img, i});
  }
  GaussianSet set = truth;
  TrainOptions o;
  o.iterations = 400;
  o.densify_from = 10000;
  o.lr_exposure = 0.01;
  o.lr_colour = o.lr_opacity = o.lr_log_scale = o.lr_rotation = o.lr_mean_init = o.lr_mean_final = 0;  // exposure only
  Trainer trainer(&set, &views, 2, 1.0, o);
  trainer.Train();
  EXPECT_NEAR(trainer.exposures()[1].log_gain, darker.log_gain, 0.05);
  EXPECT_NEAR(trainer.exposures()[1].bias, darker.bias, 0.02);
  EXPECT_NEAR(trainer.exposures()[0].log_gain, 0.0, 0.02);
}

// Targets rendered from a degree-1 map whose colour changes with the viewing direction: trained
// from zero bands (colour only, geometry frozen), degree 1 reproduces them, degree 0 cannot.
TEST(MapTrainer, ShDegreeOneLearnsViewDependentColourThatDegreeZeroCannot) {
  GaussianSet truth = GridSet(6);
  truth.sh_degree = 1;
  for (Gaussian& g : truth.gaussians) g.sh_rest = {0.0, 0.0, -0.8};  // colour + 0.8 C1 x_dir
  std::vector<TrainingView> views;
  for (double x : {-0.4, -0.15, 0.15, 0.4}) {
    const View v = TestView(x);
    views.push_back({v, Render(truth, v, RasterOptions{}).image, 0});
  }
  auto trained_psnr = [&](int degree) {
    GaussianSet set = truth;
    set.sh_degree = degree;
    for (Gaussian& g : set.gaussians) g.sh_rest.clear();
    TrainOptions o;
    o.iterations = 300;
    o.densify_from = 10000;
    o.optimize_exposure = false;
    o.lr_opacity = o.lr_log_scale = o.lr_rotation = o.lr_mean_init = o.lr_mean_final = 0;
    o.lr_sh_rest = 0.01;
    o.sh_band_every = 0;
    Trainer trainer(&set, &views, 1, 1.0, o);
    trainer.Train();
    double s = 0;
    for (const auto& v : views) s += Psnr(Render(set, v.view, RasterOptions{}).image, v.target);
    return s / views.size();
  };
  const double flat = trained_psnr(0), sh = trained_psnr(1);
  EXPECT_GT(sh, flat + 15.0) << "degree 0: " << flat << " dB, degree 1: " << sh << " dB";
  EXPECT_GT(sh, 50.0);  // measured: 35.5 dB at degree 0, 64.1 at degree 1
}

TEST(MapDensify, ClonesAndSplitsCarryTheShBands) {
  GaussianSet set;
  set.sh_degree = 1;
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 2), 0.005, 0.8, 0.5));  // clone
  set.gaussians.push_back(MakeGaussian(Vec3(1, 0, 2), 0.05, 0.8, 0.5));   // split
  set.gaussians[0].sh_rest = {0.1, 0.2, 0.3};
  set.gaussians[1].sh_rest = {-0.1, -0.2, -0.3};
  GaussianAdam adam;
  adam.SetRestStride(set.RestStride());
  adam.Resize(set.size());
  DensifyStats stats;
  stats.Resize(set.size());
  stats.Add({1e-3, 1e-3}, {true, true});
  std::mt19937_64 rng(1);
  DensifyAndPrune(DensifyOptions{}, 1.0, &rng, &stats, &set, &adam);
  ASSERT_EQ(set.size(), 4u);  // the original small one, its clone, the large one's two children
  int small = 0, children = 0;
  for (const Gaussian& g : set.gaussians) {
    if (g.scale().x() < 0.01) {
      EXPECT_EQ(g.sh_rest, std::vector<double>({0.1, 0.2, 0.3}));
      ++small;
    } else {
      EXPECT_EQ(g.sh_rest, std::vector<double>({-0.1, -0.2, -0.3}));
      ++children;
    }
  }
  EXPECT_EQ(small, 2);
  EXPECT_EQ(children, 2);
  EXPECT_EQ(adam.size(), set.size());
}

TEST(MapDensify, ClonesSmallSplitsLargePrunesTransparent) {
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 2), 0.005, 0.8, 0.5));  // small, high gradient: clone
  set.gaussians.push_back(MakeGaussian(Vec3(1, 0, 2), 0.05, 0.8, 0.5));   // large, high gradient: split
  set.gaussians.push_back(MakeGaussian(Vec3(2, 0, 2), 0.005, 0.001, 0.5));  // transparent: pruned
  set.gaussians.push_back(MakeGaussian(Vec3(3, 0, 2), 0.005, 0.8, 0.5));  // low gradient: kept as is
  GaussianAdam adam;
  adam.Resize(set.size());
  DensifyStats stats;
  stats.Resize(set.size());
  stats.Add({1e-3, 1e-3, 0, 1e-6}, {true, true, true, true});
  std::mt19937_64 rng(1);
  DensifyOptions o;
  const DensifyResult r = DensifyAndPrune(o, 1.0, &rng, &stats, &set, &adam);
  EXPECT_EQ(r.cloned, 1u);
  EXPECT_EQ(r.split, 1u);
  EXPECT_EQ(r.pruned, 1u);
  ASSERT_EQ(set.size(), 5u);  // 4 - split - pruned + clone + 2 children
  EXPECT_EQ(adam.size(), set.size());
  int children = 0;
  for (const Gaussian& g : set.gaussians)
    if (std::abs(g.scale().x() - 0.05 / o.split_factor) < 1e-12) ++children;
  EXPECT_EQ(children, 2);
  for (const Gaussian& g : set.gaussians) EXPECT_GT(g.opacity(), 0.01);
}

}  // namespace
}  // namespace dkvins::map
