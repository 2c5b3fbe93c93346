// Fundamental-matrix RANSAC on synthetic correspondences: a true two-view geometry (with
// noise and some outliers) is accepted with its inliers found; shuffled or random matches
// leave too few inliers to pass the loop gate.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/error.h"
#include "loop/epipolar_check.h"

namespace dkvins::loop {
namespace {

constexpr double kFocal = 458.0;

struct TwoViews {
  std::vector<Vec2> a, b;
};

// Points 2-8 m in front of camera A; camera B moved by T_A_B. Pixel noise sigma_px.
TwoViews MakeViews(int n, const SE3& T_A_B, double sigma_px, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.5, 1.5), z(2, 8);
  std::normal_distribution<double> noise(0, sigma_px / kFocal);
  TwoViews v;
  const SE3 T_B_A = T_A_B.Inverse();
  while (static_cast<int>(v.a.size()) < n) {
    const Vec3 pa(u(*rng) * 2, u(*rng) * 1.3, z(*rng));
    const Vec3 pb = T_B_A * pa;
    if (pb.z() < 0.5) continue;
    const Vec2 xa = pa.head<2>() / pa.z(), xb = pb.head<2>() / pb.z();
    if (xa.cwiseAbs().maxCoeff() > 0.8 || xb.cwiseAbs().maxCoeff() > 0.8) continue;  // in the image
    v.a.push_back(xa + Vec2(noise(*rng), noise(*rng)));
    v.b.push_back(xb + Vec2(noise(*rng), noise(*rng)));
  }
  return v;
}

const SE3 kLoopMotion(so3::ExpQuat(Vec3(0.05, -0.2, 0.08)), Vec3(0.4, -0.1, 0.15));

TEST(FundamentalRansac, TrueGeometryIsAcceptedAndOutliersAreFlagged) {
  std::mt19937 rng(3);
  TwoViews v = MakeViews(120, kLoopMotion, 0.5, &rng);
  // 20 % outliers: random points in the second view.
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  std::vector<bool> outlier(v.a.size(), false);
  for (size_t k = 0; k < v.a.size(); k += 5) {
    v.b[k] = Vec2(u(rng), u(rng));
    outlier[k] = true;
  }
  const auto r = FundamentalRansac(v.a, v.b, kFocal, 2.0);
  ASSERT_TRUE(r.ok);
  int true_inliers_found = 0, outliers_accepted = 0;
  for (size_t k = 0; k < v.a.size(); ++k) {
    if (!outlier[k]) true_inliers_found += r.inlier[k];
    if (outlier[k]) outliers_accepted += r.inlier[k];
  }
  std::cout << "true geometry: " << r.inliers << " inliers of " << v.a.size() << " (" << outliers_accepted
            << " of 24 outliers within the threshold)\n";
  EXPECT_GE(true_inliers_found, 90);  // of 96 (0.5 px noise, 2 px threshold)
  EXPECT_LE(outliers_accepted, 4);    // a random point lies within 2 px of its epipolar line rarely
}

TEST(FundamentalRansac, ShuffledAndRandomMatchesAreRejectedByTheLoopGate) {
  std::mt19937 rng(4);
  const int min_inliers = 20;  // the loop detector's default
  for (int trial = 0; trial < 5; ++trial) {
    TwoViews v = MakeViews(100, kLoopMotion, 0.5, &rng);
    // Shuffled: the same points, wrong correspondences (a wrong place with similar content).
    std::vector<Vec2> shuffled = v.b;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    const auto rs = FundamentalRansac(v.a, shuffled, kFocal, 2.0);
    EXPECT_LT(rs.inliers, min_inliers) << "trial " << trial;
    // Random: unrelated points.
    std::uniform_real_distribution<double> u(-0.8, 0.8);
    std::vector<Vec2> random(v.a.size());
    for (auto& p : random) p = Vec2(u(rng), u(rng));
    const auto rr = FundamentalRansac(v.a, random, kFocal, 2.0);
    EXPECT_LT(rr.inliers, min_inliers) << "trial " << trial;
    // The true matches of the same trial pass.
    EXPECT_GE(FundamentalRansac(v.a, v.b, kFocal, 2.0).inliers, 90) << "trial " << trial;
  }
}

TEST(FundamentalRansac, DeterministicAndBadInputIsAClearError) {
  std::mt19937 rng(5);
  const TwoViews v = MakeViews(60, kLoopMotion, 1.0, &rng);
  const auto r1 = FundamentalRansac(v.a, v.b, kFocal, 2.0), r2 = FundamentalRansac(v.a, v.b, kFocal, 2.0);
  EXPECT_EQ(r1.inlier, r2.inlier);
  // Fewer than 8 matches: no model, no inliers.
  const std::vector<Vec2> few(v.a.begin(), v.a.begin() + 7), few_b(v.b.begin(), v.b.begin() + 7);
  const auto r3 = FundamentalRansac(few, few_b, kFocal, 2.0);
  EXPECT_FALSE(r3.ok);
  EXPECT_EQ(r3.inliers, 0);
  EXPECT_THROW(FundamentalRansac(v.a, few_b, kFocal, 2.0), DataError);
  EXPECT_THROW(FundamentalRansac(v.a, v.b, 0.0, 2.0), DataError);
  std::vector<Vec2> nan = v.b;
  nan[3].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(FundamentalRansac(v.a, nan, kFocal, 2.0), DataError);
}

}  // namespace
}  // namespace dkvins::loop
