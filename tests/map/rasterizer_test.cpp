// Rasterizer forward (closed-form cases, determinism) and backward (every parameter's analytic
// gradient against central differences of the rendered loss).
#include "map/rasterizer.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace dkvins::map {
namespace {

View SmallPinholeView() {
  View v;
  v.pinhole = {40.0, 42.0, 19.5, 15.0, 40, 30};  // 3 x 2 tiles of 16 px
  v.T_C_W = SE3(Quat(Eigen::AngleAxisd(0.1, Vec3(0.2, 1, 0.3).normalized())), Vec3(0.05, -0.02, 0.1));
  return v;
}

GaussianSet RandomSet(int n, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  GaussianSet set;
  set.channels = channels;
  for (int i = 0; i < n; ++i) {
    Gaussian g = MakeGaussian(Vec3(0.4 * u(rng), 0.3 * u(rng), 2.0 + 0.5 * u(rng)), 0.1, 0.6 + 0.3 * u(rng), 0.5);
    for (int k = 0; k < 3; ++k) g.p[kLogScale + k] = std::log(0.08 + 0.05 * u(rng));
    g.set_rotation(Quat(1.0 + 0.2 * u(rng), 0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)));  // not unit
    for (int c = 0; c < 3; ++c) g.p[kColour + c] = 0.5 + 0.4 * u(rng);
    set.gaussians.push_back(g);
  }
  return set;
}

Image RandomWeights(int w, int h, int c, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Image img(w, h, c);
  for (double& v : img.data) v = u(rng);
  return img;
}

double WeightedSum(const Image& img, const Image& w) {
  double s = 0;
  for (size_t i = 0; i < img.data.size(); ++i) s += img.data[i] * w.data[i];
  return s;
}

// Analytic vs central-difference gradient of sum(w * render) for every parameter of every Gaussian.
void ExpectGradientsMatch(GaussianSet set, const View& view, RasterOptions o, double tol) {
  const Image w = RandomWeights(view.width(), view.height(), set.channels, 7);
  const RenderResult r = Render(set, view, o);
  const RenderGradients grads = RenderBackward(set, view, o, r, w);
  const double h = 1e-6;
  int checked = 0;
  for (size_t i = 0; i < set.size(); ++i) {
    ASSERT_TRUE(grads.visible[i]) << "Gaussian " << i << " is outside the test view";
    for (int k = 0; k < kNumParams; ++k) {
      if (k >= kColour + set.channels) continue;
      GaussianSet plus = set, minus = set;
      plus.gaussians[i].p[k] += h;
      minus.gaussians[i].p[k] -= h;
      const double numeric =
          (WeightedSum(Render(plus, view, o).image, w) - WeightedSum(Render(minus, view, o).image, w)) / (2 * h);
      const double analytic = grads.params[i][k];
      EXPECT_NEAR(analytic, numeric, tol * std::max(1.0, std::abs(numeric)))
          << "Gaussian " << i << " parameter " << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

// Analytic vs central-difference gradient of sum(w * render) for the camera pose perturbed on the
// left, T_C_W <- Exp(xi) T_C_W, each of the six components of xi = (rho, phi).
void ExpectPoseGradientMatches(const GaussianSet& set, const View& view, const RasterOptions& o, double tol) {
  const Image w = RandomWeights(view.width(), view.height(), set.channels, 9);
  const RenderGradients grads = RenderBackward(set, view, o, Render(set, view, o), w, true);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d[k] = h;
    View plus = view, minus = view;
    plus.T_C_W = SE3::Exp(d) * view.T_C_W;
    minus.T_C_W = SE3::Exp(-d) * view.T_C_W;
    const double numeric =
        (WeightedSum(Render(set, plus, o).image, w) - WeightedSum(Render(set, minus, o).image, w)) / (2 * h);
    EXPECT_NEAR(grads.pose[k], numeric, tol * std::max(1.0, std::abs(numeric))) << "pose component " << k;
    EXPECT_GT(std::abs(numeric), 1e-3) << "pose component " << k << " does not change the test render";
  }
}

TEST(MapRasterizer, SingleGaussianCentrePixelIsOpacityTimesColour) {
  View v;
  v.pinhole = {50, 50, 10, 10, 21, 21};
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 2), 0.05, 0.7, 0.8));
  RasterOptions o;
  const RenderResult r = Render(set, v, o);
  EXPECT_NEAR(r.image.at(0, 10, 10), 0.7 * 0.8, 1e-12);
  EXPECT_NEAR(r.transmittance[10 * 21 + 10], 0.3, 1e-12);
  // Isotropic: sigma^2 = (fx s / z)^2 + dilation; one pixel right of the centre.
  const double var = std::pow(50 * 0.05 / 2, 2) + o.dilation;
  EXPECT_NEAR(r.image.at(0, 10, 11), 0.7 * std::exp(-0.5 / var) * 0.8, 1e-12);
  EXPECT_EQ(r.image.at(0, 0, 0), 0.0);  // far outside the 3-sigma footprint
}

TEST(MapRasterizer, FrontGaussianOccludesBackOneWhateverTheListOrder) {
  View v;
  v.pinhole = {50, 50, 10, 10, 21, 21};
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 4), 0.2, 0.9, 0.2));  // behind, listed first
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 2), 0.2, 0.9, 1.0));  // in front
  const RenderResult r = Render(set, v, RasterOptions{});
  const double a = 0.9;  // both are ~flat at the centre pixel
  EXPECT_NEAR(r.image.at(0, 10, 10), a * 1.0 + (1 - a) * a * 0.2, 1e-9);
}

TEST(MapRasterizer, EarlyStopLeavesTransmittanceAboveThreshold) {
  View v;
  v.pinhole = {50, 50, 10, 10, 21, 21};
  GaussianSet set;
  for (int i = 0; i < 10; ++i) set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 2 + 0.1 * i), 0.3, 0.99, 0.5));
  RasterOptions o;
  const RenderResult r = Render(set, v, o);
  const double T = r.transmittance[10 * 21 + 10];
  EXPECT_GE(T, o.min_transmittance);
  EXPECT_LT(T, 1e-3);  // 0.01^k: stopped after two splats
  EXPECT_EQ(r.last_entry[10 * 21 + 10] - r.tile_start[0], 2);
}

// The tile rasterizer blends splat by splat over each row's covered pixels; per pixel that must be
// the plain definition: every visible splat whose box covers the pixel, front to back (ties by
// index), with the alpha clamp, the 1/255 skip and the early stop.
TEST(MapRasterizer, RenderMatchesPerPixelFrontToBackBlending) {
  const View v = SmallPinholeView();
  GaussianSet set = RandomSet(200, 3, 7);  // deep, overlapping lists across tile borders
  for (size_t i = 0; i < set.size(); i += 3) set.gaussians[i].p[kOpacity] = 4.0;  // some alphas clamp
  RasterOptions o;
  o.background = {0.1, 0.2, 0.3};
  const RenderResult r = Render(set, v, o);
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(set.size()); ++i)
    if (r.splats[i].visible) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](int i, int j) {
    return r.splats[i].depth < r.splats[j].depth || (r.splats[i].depth == r.splats[j].depth && i < j);
  });
  ASSERT_GT(order.size(), 100u);
  int stopped = 0;
  for (int y = 0; y < v.height(); ++y)
    for (int x = 0; x < v.width(); ++x) {
      double T = 1.0, col[3] = {0, 0, 0};
      for (int i : order) {
        const Splat2D& s = r.splats[i];
        if (std::abs(x - s.uv.x()) > s.radius || std::abs(y - s.uv.y()) > s.radius) continue;
        const double dx = x - s.uv.x(), dy = y - s.uv.y();
        const double power = -0.5 * (s.conic[0] * dx * dx + s.conic[2] * dy * dy) - s.conic[1] * dx * dy;
        if (power > 0) continue;
        const double alpha = std::min(o.max_alpha, s.opacity * std::exp(power));
        if (alpha < o.min_alpha) continue;
        if (T * (1.0 - alpha) < o.min_transmittance) {
          ++stopped;
          break;
        }
        for (int c = 0; c < 3; ++c) col[c] += set.gaussians[i].colour(c) * alpha * T;
        T *= 1.0 - alpha;
      }
      ASSERT_NEAR(r.transmittance[size_t(y) * v.width() + x], T, 1e-12) << x << " " << y;
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(r.image.at(c, y, x), col[c] + T * o.background[c], 1e-12) << x << " " << y;
    }
  EXPECT_GT(stopped, 0);  // the early stop was exercised
}

TEST(MapRasterizer, ResultDoesNotDependOnThreadCount) {
  const View v = SmallPinholeView();
  const GaussianSet set = RandomSet(30, 3, 3);
  RasterOptions one, four;
  one.threads = 1;
  four.threads = 4;
  const RenderResult a = Render(set, v, one), b = Render(set, v, four);
  EXPECT_EQ(a.image.data, b.image.data);
  const Image w = RandomWeights(v.width(), v.height(), 3, 1);
  const RenderGradients ga = RenderBackward(set, v, one, a, w, true), gb = RenderBackward(set, v, four, b, w, true);
  EXPECT_EQ(ga.params, gb.params);
  EXPECT_EQ(ga.pose, gb.pose);
}

TEST(MapRasterizer, PinholeGradientsMatchFiniteDifferencesGrey) {
  ExpectGradientsMatch(RandomSet(6, 1, 11), SmallPinholeView(), RasterOptions{}, 1e-5);
}

TEST(MapRasterizer, PinholeGradientsMatchFiniteDifferencesRgbWithBackground) {
  RasterOptions o;
  o.background = {0.2, 0.5, 0.9};
  ExpectGradientsMatch(RandomSet(6, 3, 12), SmallPinholeView(), o, 1e-5);
}

// 40x30 with EuRoC-like radial-tangential distortion.
Camera SmallDistortedCamera() {
  CameraIntrinsics k;
  k.width = 40;
  k.height = 30;
  k.fx = 40;
  k.fy = 42;
  k.cx = 19.5;
  k.cy = 15;
  k.coeffs = {-0.28, 0.07, 0.0002, 0.00002};
  return Camera(k);
}

TEST(MapRasterizer, DistortedCameraGradientsMatchFiniteDifferences) {
  const Camera cam = SmallDistortedCamera();
  View v = SmallPinholeView();
  v.camera = &cam;
  // dJ/dp is a central difference of the analytic J: a looser tolerance.
  ExpectGradientsMatch(RandomSet(6, 1, 13), v, RasterOptions{}, 1e-4);
}

TEST(MapRasterizer, CameraPoseGradientMatchesFiniteDifferencesPinhole) {
  ExpectPoseGradientMatches(RandomSet(8, 1, 21), SmallPinholeView(), RasterOptions{}, 1e-5);
}

TEST(MapRasterizer, CameraPoseGradientMatchesFiniteDifferencesRgbWithBackground) {
  RasterOptions o;
  o.background = {0.2, 0.5, 0.9};
  ExpectPoseGradientMatches(RandomSet(8, 3, 22), SmallPinholeView(), o, 1e-5);
}

TEST(MapRasterizer, CameraPoseGradientMatchesFiniteDifferencesDistorted) {
  const Camera cam = SmallDistortedCamera();
  View v = SmallPinholeView();
  v.camera = &cam;
  ExpectPoseGradientMatches(RandomSet(8, 1, 23), v, RasterOptions{}, 1e-4);
}

}  // namespace
}  // namespace dkvins::map
