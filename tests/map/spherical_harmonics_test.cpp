// Spherical-harmonic colour: the basis is orthonormal on the sphere (so its constants are the
// real SH's), its analytic gradients match central differences (coefficients and direction,
// degrees 1..3, with the clamp), and the band rotation reproduces the colour of a turned world.
#include "map/spherical_harmonics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace dkvins::map {
namespace {

std::vector<double> RandomRest(int degree, int channels, unsigned seed, double amplitude = 0.3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  std::vector<double> rest(channels * ShRestPerChannel(degree));
  for (double& r : rest) r = u(rng);
  return rest;
}

TEST(MapSphericalHarmonics, BasisUpToDegreeThreeIsOrthonormalOnTheSphere) {
  constexpr int n = ShCoefficients(3);
  double gram[n][n] = {};
  const int rings = 200, sectors = 400;  // midpoint rule in (theta, phi)
  for (int i = 0; i < rings; ++i) {
    const double theta = M_PI * (i + 0.5) / rings;
    for (int j = 0; j < sectors; ++j) {
      const double phi = 2 * M_PI * (j + 0.5) / sectors;
      const double w = std::sin(theta) * (M_PI / rings) * (2 * M_PI / sectors);
      double Y[n];
      ShBasis(3, Vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)), Y);
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) gram[a][b] += w * Y[a] * Y[b];
    }
  }
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) EXPECT_NEAR(gram[a][b], a == b ? 1.0 : 0.0, 1e-4) << a << " " << b;
}

TEST(MapSphericalHarmonics, BasisGradientMatchesFiniteDifferences) {
  const Vec3 d = Vec3(0.3, -0.5, 0.8).normalized();
  constexpr int n = ShCoefficients(3);
  double Y[n], Yp[n], Ym[n];
  Vec3 dY[n];
  ShBasis(3, d, Y, dY);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Vec3 dp = d, dm = d;
    dp[k] += h;
    dm[k] -= h;
    ShBasis(3, dp, Yp);
    ShBasis(3, dm, Ym);
    for (int j = 0; j < n; ++j) EXPECT_NEAR(dY[j][k], (Yp[j] - Ym[j]) / (2 * h), 1e-7) << "basis " << j << " axis " << k;
  }
}

// d colour / d rest and d colour / d v (v = mean - camera centre, not unit) for each degree,
// as sum_c w_c colour_c.
void ExpectColourGradientsMatch(int degree, int channels, const double* dc) {
  const std::vector<double> rest = RandomRest(degree, channels, 5 + degree);
  const Vec3 v(0.7, -1.1, 2.3);
  const double w[3] = {0.9, -0.6, 1.3};
  auto loss = [&](const std::vector<double>& r, const Vec3& x) {
    double col[3];
    bool clamped[3];
    ShColour(degree, channels, dc, r, x, col, clamped);
    double s = 0;
    for (int c = 0; c < channels; ++c) s += w[c] * col[c];
    return s;
  };
  double col[3];
  bool clamped[3];
  ShColour(degree, channels, dc, rest, v, col, clamped);
  std::vector<double> g_rest(rest.size(), 0.0);
  const Vec3 g_v = ShColourBackward(degree, channels, rest, v, w, clamped, g_rest.data());
  const double h = 1e-6;
  for (size_t k = 0; k < rest.size(); ++k) {
    std::vector<double> p = rest, m = rest;
    p[k] += h;
    m[k] -= h;
    EXPECT_NEAR(g_rest[k], (loss(p, v) - loss(m, v)) / (2 * h), 1e-7) << "degree " << degree << " coefficient " << k;
  }
  for (int k = 0; k < 3; ++k) {
    Vec3 p = v, m = v;
    p[k] += h;
    m[k] -= h;
    const double numeric = (loss(rest, p) - loss(rest, m)) / (2 * h);
    EXPECT_NEAR(g_v[k], numeric, 1e-7) << "degree " << degree << " direction axis " << k;
    EXPECT_GT(std::abs(g_v.norm()), 1e-3) << "degree " << degree << ": the direction does not change the colour";
  }
}

TEST(MapSphericalHarmonics, ColourGradientsMatchFiniteDifferencesDegreesOneToThree) {
  const double dc[3] = {0.5, 0.6, 0.7};
  for (int degree = 1; degree <= 3; ++degree) {
    ExpectColourGradientsMatch(degree, 1, dc);
    ExpectColourGradientsMatch(degree, 3, dc);
  }
}

TEST(MapSphericalHarmonics, ClampedChannelHasZeroColourAndNoGradient) {
  const double dc[3] = {-0.5, 0.6, 0.7};  // channel 0 far below what its bands can lift
  const std::vector<double> rest = RandomRest(2, 3, 3, 0.05);
  double col[3];
  bool clamped[3];
  const Vec3 v(0.2, 0.1, 1.0);
  ShColour(2, 3, dc, rest, v, col, clamped);
  EXPECT_TRUE(clamped[0]);
  EXPECT_FALSE(clamped[1]);
  EXPECT_EQ(col[0], 0.0);
  const double w[3] = {1.0, 0.0, 0.0};
  std::vector<double> g_rest(rest.size(), 0.0);
  const Vec3 g_v = ShColourBackward(2, 3, rest, v, w, clamped, g_rest.data());
  for (double g : g_rest) EXPECT_EQ(g, 0.0);
  EXPECT_EQ(g_v, Vec3::Zero());
}

TEST(MapSphericalHarmonics, RotatedCoefficientsGiveTheOldColourAlongTheRotatedDirection) {
  const Mat3 R = Quat(Eigen::AngleAxisd(1.1, Vec3(0.3, -0.8, 0.5).normalized())).toRotationMatrix();
  const double dc[3] = {0.5, 0.4, 0.6};
  std::mt19937 rng(2);
  std::normal_distribution<double> n01;
  for (int degree = 1; degree <= 3; ++degree) {
    const std::vector<double> rest = RandomRest(degree, 3, 11 + degree);
    std::vector<double> turned = rest;
    RotateSh(degree, 3, R, &turned);
    for (int i = 0; i < 20; ++i) {
      const Vec3 d(n01(rng), n01(rng), n01(rng));
      double before[3], after[3];
      bool clamped[3];
      ShColour(degree, 3, dc, rest, d, before, clamped);
      ShColour(degree, 3, dc, turned, R * d, after, clamped);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(after[c], before[c], 1e-12) << "degree " << degree << " channel " << c;
    }
  }
}

}  // namespace
}  // namespace dkvins::map
