// View-dependent colour through the rasterizer: the rendered loss's analytic gradients with
// respect to every SH coefficient, band 0 (with a clamped channel) and the mean (which the
// colour's direction depends on), and to the camera pose (through the camera centre), against
// central differences at degrees 2 and 3; a set of higher degree with zero bands renders
// exactly as degree 0.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "map/rasterizer.h"

namespace dkvins::map {
namespace {

View SmallView() {
  View v;
  v.pinhole = {40.0, 42.0, 19.5, 15.0, 40, 30};
  v.T_C_W = SE3(Quat(Eigen::AngleAxisd(0.1, Vec3(0.2, 1, 0.3).normalized())), Vec3(0.05, -0.02, 0.1));
  return v;
}

// Splats close to the camera and spread across the view, so the direction varies strongly.
GaussianSet ShSet(int n, int channels, int degree, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  GaussianSet set;
  set.channels = channels;
  set.sh_degree = degree;
  for (int i = 0; i < n; ++i) {
    Gaussian g = MakeGaussian(Vec3(0.5 * u(rng), 0.35 * u(rng), 1.2 + 0.3 * u(rng)), 0.06, 0.6 + 0.3 * u(rng), 0.5);
    g.set_rotation(Quat(1.0 + 0.2 * u(rng), 0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)));
    for (int c = 0; c < 3; ++c) g.p[kColour + c] = 0.5 + 0.3 * u(rng);
    g.sh_rest.resize(set.RestStride());
    for (double& r : g.sh_rest) r = 0.1 * u(rng);
    set.gaussians.push_back(g);
  }
  return set;
}

Image Weights(const View& v, int channels) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Image img(v.width(), v.height(), channels);
  for (double& x : img.data) x = u(rng);
  return img;
}

double Loss(const GaussianSet& set, const View& view, const Image& w) {
  const Image img = Render(set, view, RasterOptions{}).image;
  double s = 0;
  for (size_t i = 0; i < img.data.size(); ++i) s += img.data[i] * w.data[i];
  return s;
}

void ExpectShAndMeanGradientsMatch(const GaussianSet& set) {
  const View view = SmallView();
  const Image w = Weights(view, set.channels);
  const RasterOptions o;
  const RenderResult r = Render(set, view, o);
  const RenderGradients g = RenderBackward(set, view, o, r, w);
  const size_t stride = set.RestStride();
  ASSERT_EQ(g.sh_rest.size(), set.size() * stride);
  const double h = 1e-6;
  for (size_t i = 0; i < set.size(); ++i) {
    ASSERT_TRUE(g.visible[i]) << "Gaussian " << i;
    for (size_t k = 0; k < stride; ++k) {
      GaussianSet p = set, m = set;
      p.gaussians[i].sh_rest[k] += h;
      m.gaussians[i].sh_rest[k] -= h;
      const double numeric = (Loss(p, view, w) - Loss(m, view, w)) / (2 * h);
      EXPECT_NEAR(g.sh_rest[i * stride + k], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
          << "Gaussian " << i << " SH coefficient " << k;
    }
    for (int c = 0; c < set.channels; ++c) {  // band 0, zero where the colour clamps
      GaussianSet p = set, m = set;
      p.gaussians[i].p[kColour + c] += h;
      m.gaussians[i].p[kColour + c] -= h;
      const double numeric = (Loss(p, view, w) - Loss(m, view, w)) / (2 * h);
      EXPECT_NEAR(g.params[i][kColour + c], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
          << "Gaussian " << i << " colour " << c;
    }
    for (int k = 0; k < 3; ++k) {
      GaussianSet p = set, m = set;
      p.gaussians[i].p[kMean + k] += h;
      m.gaussians[i].p[kMean + k] -= h;
      const double numeric = (Loss(p, view, w) - Loss(m, view, w)) / (2 * h);
      EXPECT_NEAR(g.params[i][kMean + k], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
          << "Gaussian " << i << " mean " << k;
    }
  }
}

// Gaussian 0's channel 0 is clamped to black (dc far below what its bands add): no gradient.
GaussianSet WithClampedChannel(GaussianSet set) {
  set.gaussians[0].p[kColour] = -0.8;
  return set;
}

TEST(MapShRender, ShCoefficientAndMeanGradientsMatchFiniteDifferencesDegree3Grey) {
  ExpectShAndMeanGradientsMatch(WithClampedChannel(ShSet(5, 1, 3, 31)));
}

TEST(MapShRender, ShCoefficientAndMeanGradientsMatchFiniteDifferencesDegree2Rgb) {
  ExpectShAndMeanGradientsMatch(WithClampedChannel(ShSet(5, 3, 2, 32)));
}

TEST(MapShRender, CameraPoseGradientMatchesFiniteDifferencesDegree2) {
  const GaussianSet set = ShSet(6, 3, 2, 34);
  const View view = SmallView();
  const Image w = Weights(view, 3);
  const RenderGradients g = RenderBackward(set, view, RasterOptions{}, Render(set, view, RasterOptions{}), w, true);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d[k] = h;
    View p = view, m = view;
    p.T_C_W = SE3::Exp(d) * view.T_C_W;
    m.T_C_W = SE3::Exp(-d) * view.T_C_W;
    const double numeric = (Loss(set, p, w) - Loss(set, m, w)) / (2 * h);
    EXPECT_NEAR(g.pose[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "pose component " << k;
  }
}

TEST(MapShRender, HigherDegreeWithZeroBandsRendersExactlyAsDegreeZero) {
  GaussianSet set = ShSet(20, 3, 0, 35), zero = set;
  for (Gaussian& g : set.gaussians) g.sh_rest.clear();
  zero.sh_degree = 3;
  for (Gaussian& g : zero.gaussians) g.sh_rest.assign(zero.RestStride(), 0.0);
  EXPECT_EQ(Render(set, SmallView(), RasterOptions{}).image.data, Render(zero, SmallView(), RasterOptions{}).image.data);
}

TEST(MapShRender, WrongCoefficientCountOrDegreeIsAnError) {
  GaussianSet set = ShSet(3, 3, 2, 36);
  set.gaussians[1].sh_rest.resize(5);
  EXPECT_THROW(Render(set, SmallView(), RasterOptions{}), Error);
  set = ShSet(3, 1, 1, 37);
  set.sh_degree = 4;
  EXPECT_THROW(Render(set, SmallView(), RasterOptions{}), Error);
}

}  // namespace
}  // namespace dkvins::map
