#include "frontend/epipolar.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace dkvins::frontend {
namespace {

// A slightly rotated stereo rig with a 0.11 m mostly-horizontal baseline (EuRoC-like).
SE3 TestRig() { return SE3(so3::Exp(Vec3(0.01, -0.02, 0.005)), Vec3(-0.11, 0.002, 0.001)); }

Vec2 Normalize(const Vec3& p) { return p.head<2>() / p.z(); }

TEST(Epipolar, EssentialMatrixIsSkewTimesRotation) {
  const SE3 T = TestRig();
  const Mat3 E = EssentialMatrix(T);
  EXPECT_LT((E - Hat(T.t()) * T.R()).norm(), 1e-15);
  // Rank 2 with two equal singular values |t|.
  Eigen::JacobiSVD<Mat3> svd(E);
  EXPECT_NEAR(svd.singularValues()(0), T.t().norm(), 1e-12);
  EXPECT_NEAR(svd.singularValues()(1), T.t().norm(), 1e-12);
  EXPECT_NEAR(svd.singularValues()(2), 0.0, 1e-12);
}

TEST(Epipolar, TrueMatchesHaveZeroDistance) {
  const SE3 T_C1_C0 = TestRig();
  const Mat3 E = EssentialMatrix(T_C1_C0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6), z(0.5, 20.0);
  for (int i = 0; i < 100; ++i) {
    const Vec3 p0(u(rng), u(rng), 1.0);
    const Vec3 P0 = p0 * z(rng);
    const Vec3 P1 = T_C1_C0 * P0;
    EXPECT_LT(EpipolarDistancePx(Normalize(P0), Normalize(P1), E, 460.0), 1e-9);
  }
}

TEST(Epipolar, DistanceIsPerpendicularOffsetInPixels) {
  const SE3 T_C1_C0 = TestRig();
  const Mat3 E = EssentialMatrix(T_C1_C0);
  const double f = 457.0;
  const Vec3 P0(0.3, -0.2, 3.0);
  const Vec2 xy0 = Normalize(P0), xy1 = Normalize(T_C1_C0 * P0);
  const Vec3 l = E * Vec3(xy0.x(), xy0.y(), 1.0);
  const Vec2 normal = l.head<2>().normalized();
  const Vec2 along(-normal.y(), normal.x());
  for (double d_px : {0.25, 1.0, 3.0, 10.0}) {
    // Off the line by d_px pixels: distance d_px; along the line: still zero.
    EXPECT_NEAR(EpipolarDistancePx(xy0, xy1 + normal * (d_px / f), E, f), d_px, 1e-9);
    EXPECT_NEAR(EpipolarDistancePx(xy0, xy1 - normal * (d_px / f), E, f), d_px, 1e-9);
    EXPECT_LT(EpipolarDistancePx(xy0, xy1 + along * (d_px / f), E, f), 1e-9);
  }
  // Scales linearly with the focal length.
  EXPECT_NEAR(EpipolarDistancePx(xy0, xy1 + normal * 0.01, E, 2 * f), 2 * f * 0.01, 1e-9);
}

TEST(Epipolar, PureHorizontalBaselineGivesRowDifference) {
  // Rectified rig: epipolar lines are image rows, the distance is the row offset.
  const Mat3 E = EssentialMatrix(SE3(Mat3::Identity(), Vec3(-0.1, 0, 0)));
  EXPECT_NEAR(EpipolarDistancePx(Vec2(0.1, 0.2), Vec2(0.05, 0.2 + 2.0 / 400.0), E, 400.0), 2.0, 1e-12);
  EXPECT_NEAR(EpipolarDistancePx(Vec2(0.1, 0.2), Vec2(-0.3, 0.2), E, 400.0), 0.0, 1e-12);
}

TEST(Epipolar, DegenerateLineIsInfinite) {
  EXPECT_TRUE(std::isinf(EpipolarDistancePx(Vec2(0.1, 0.2), Vec2(0.1, 0.2), Mat3::Zero(), 400.0)));
}

// Fisheye rays: true matches at and beyond 90 deg off the axis (z <= 0) have zero angular
// distance, and a bearing tilted out of the epipolar plane by an angle a has distance f * a.
TEST(Epipolar, AngleDistanceWorksForRaysBeyond90Degrees) {
  const SE3 T_C1_C0 = TestRig();
  const Mat3 E = EssentialMatrix(T_C1_C0);
  const double f = 158.0;
  std::mt19937 rng(9);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> depth(0.5, 20.0);
  int beyond90 = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3 b0 = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 P1 = T_C1_C0 * (b0 * depth(rng));
    const Vec3 b1 = P1.normalized();
    beyond90 += b0.z() <= 0.0;
    EXPECT_LT(EpipolarAngleDistancePx(b0, b1, E, f), 1e-9) << b0.transpose();
    // Tilt b1 out of the epipolar plane (about the in-plane axis perpendicular to b1).
    const Vec3 n = (E * b0).normalized();
    const Vec3 axis = n.cross(b1).normalized();
    for (double a : {0.002, 0.02}) {
      const Vec3 tilted = so3::Exp(axis * a) * b1;
      EXPECT_NEAR(EpipolarAngleDistancePx(b0, tilted, E, f), f * a, 1e-9);
    }
  }
  EXPECT_GT(beyond90, 50);
  EXPECT_TRUE(std::isinf(EpipolarAngleDistancePx(Vec3(0, 0, 1), Vec3(0, 0, 1), Mat3::Zero(), f)));
}

// Near the optical axis both distances agree; the stereo check picks by camera kind.
TEST(Epipolar, AngleAndPlanarDistancesAgreeNearTheAxis) {
  const SE3 T_C1_C0 = TestRig();
  const Mat3 E = EssentialMatrix(T_C1_C0);
  const Vec3 P0(0.01, -0.02, 3.0);
  const Vec2 xy0 = Normalize(P0), xy1 = Normalize(T_C1_C0 * P0) + Vec2(0, 2.0 / 460.0);
  const double planar = EpipolarDistancePx(xy0, xy1, E, 460.0);
  EXPECT_NEAR(planar, 2.0, 0.01);
  EXPECT_NEAR(StereoEpipolarDistancePx(xy0, xy1, E, 460.0, true), planar, 0.01);
  EXPECT_EQ(StereoEpipolarDistancePx(xy0, xy1, E, 460.0, false), planar);
}

// The estimator's normalized coordinates, refused past max_ray_angle_deg (a double-sphere lens).
TEST(Epipolar, RayToNormalizedRefusesRaysPastTheMaximumAngle) {
  CameraIntrinsics k;
  k.width = k.height = 512;
  k.fx = k.fy = 158.3;
  k.cx = k.cy = 256.0;
  k.distortion = DistortionModel::kDoubleSphere;
  k.coeffs = {-0.17, 0.59};
  const Camera cam(k);
  const RayToNormalized to60(60.0), to90(90.0);
  for (double deg : {10.0, 59.0, 61.0, 89.0, 95.0}) {
    const double a = deg * M_PI / 180.0;
    Vec2 uv, xy;
    ASSERT_TRUE(cam.Project(Vec3(std::sin(a), 0.0, std::cos(a)), &uv)) << deg;
    EXPECT_EQ(to60(cam, uv, &xy), deg < 60.0) << deg;
    EXPECT_EQ(to90(cam, uv, &xy), deg < 90.0) << deg;
    if (deg < 90.0) {
      EXPECT_NEAR(xy.x(), std::tan(a), 1e-6 * std::max(1.0, std::tan(a))) << deg;
    }
  }
}

}  // namespace
}  // namespace dkvins::frontend
