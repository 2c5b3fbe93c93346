// Double sphere and extended unified models (camera/unified_models.h): reference formulas,
// Jacobians, round trips over the valid region, invalid rays and pixels.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "camera/camera.h"
#include "core/error.h"
#include "support/numeric_diff.h"

namespace dkvins {
namespace {

using test::NumericJacobian;

// Basalt's TUM-VI 512 cam0 calibrations (../shared/data/calibrations/basalt).
CameraIntrinsics TumViDs() {
  CameraIntrinsics k;
  k.width = k.height = 512;
  k.fx = 158.28600034966977;
  k.fy = 158.2743455478755;
  k.cx = 254.96116578191653;
  k.cy = 256.8894394501779;
  k.distortion = DistortionModel::kDoubleSphere;
  k.coeffs = {-0.17213086034353243, 0.5931177593944744};
  return k;
}

CameraIntrinsics TumViEucm() {
  CameraIntrinsics k = TumViDs();
  k.fx = 191.14799836282189;
  k.fy = 191.13150963902818;
  k.cx = 254.9585771534443;
  k.cy = 256.88154645599448;
  k.distortion = DistortionModel::kExtendedUnified;
  k.coeffs = {0.6291060881178562, 1.0418067381860868};
  return k;
}

// A strongly wide variant with alpha < 0.5 (no image-radius limit; the projection limit binds).
CameraIntrinsics WideDs() {
  CameraIntrinsics k = TumViDs();
  k.fx = k.fy = 120.0;
  k.coeffs = {0.3, 0.4};
  return k;
}

CameraIntrinsics WideEucm() {
  CameraIntrinsics k = TumViEucm();
  k.fx = k.fy = 120.0;
  k.coeffs = {0.4, 1.3};
  return k;
}

std::vector<CameraIntrinsics> AllModels() { return {TumViDs(), TumViEucm(), WideDs(), WideEucm()}; }

// Reference projections written as the paper's geometric construction rather than its closed
// form: DS puts the point on the unit sphere, moves it by xi along z onto a second unit sphere,
// then projects it pinhole-wise from alpha / (1 - alpha) behind that sphere's centre; EUCM puts
// the point on the ellipsoid beta (x^2 + y^2) + z^2 = 1 and does the same from its centre.
Vec2 ReferenceDs(const CameraIntrinsics& k, const Vec3& p) {
  const double xi = k.coeffs[0], alpha = k.coeffs[1];
  const Vec3 s1 = p.normalized() + Vec3(0, 0, xi);
  const Vec3 s2 = s1.normalized();
  const double shift = alpha / (1.0 - alpha);
  const Vec2 m = s2.head<2>() / (s2.z() + shift) / (1.0 - alpha);
  return Vec2(k.fx * m.x() + k.cx, k.fy * m.y() + k.cy);
}

Vec2 ReferenceEucm(const CameraIntrinsics& k, const Vec3& p) {
  const double alpha = k.coeffs[0], beta = k.coeffs[1];
  const Vec3 e = p / std::sqrt(beta * p.head<2>().squaredNorm() + p.z() * p.z());
  const double shift = alpha / (1.0 - alpha);
  const Vec2 m = e.head<2>() / (e.z() + shift) / (1.0 - alpha);
  return Vec2(k.fx * m.x() + k.cx, k.fy * m.y() + k.cy);
}

// Rays over the whole sphere, the valid ones among them.
std::vector<Vec3> SphereRays(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Vec3> rays = {Vec3(0, 0, 1), Vec3(1e-9, 0, 1), Vec3(1, 0, 0), Vec3(0.2, -0.3, -0.1)};
  for (int i = 0; i < n; ++i) rays.push_back(Vec3(g(rng), g(rng), g(rng)) * (0.5 + 3.0 * std::abs(g(rng))));
  return rays;
}

double AngleToAxis(const Vec3& p) { return std::atan2(p.head<2>().norm(), p.z()); }

TEST(UnifiedModels, ParseNamesAndCoefficientCounts) {
  EXPECT_EQ(ParseDistortionModel("ds"), DistortionModel::kDoubleSphere);
  EXPECT_EQ(ParseDistortionModel("double-sphere"), DistortionModel::kDoubleSphere);
  EXPECT_EQ(ParseDistortionModel("eucm"), DistortionModel::kExtendedUnified);
  EXPECT_EQ(ParseDistortionModel("Extended-Unified"), DistortionModel::kExtendedUnified);
  EXPECT_EQ(ParseDistortionModel("kb4"), DistortionModel::kEquidistant);
  for (auto m : {DistortionModel::kDoubleSphere, DistortionModel::kExtendedUnified})
    EXPECT_EQ(ParseDistortionModel(ToString(m)), m);
  CameraIntrinsics k = TumViDs();
  k.coeffs.push_back(0.0);
  EXPECT_NE(k.Check().find("needs 2 coefficients"), std::string::npos) << k.Check();
}

TEST(UnifiedModels, CheckRejectsParametersOutsideTheirRange) {
  auto check = [](CameraIntrinsics k, std::vector<double> c) {
    k.coeffs = std::move(c);
    return k.Check();
  };
  EXPECT_EQ(check(TumViDs(), {-0.17, 0.59}), "");
  EXPECT_NE(check(TumViDs(), {-0.17, 1.0}), "");   // alpha = 1
  EXPECT_NE(check(TumViDs(), {-0.17, -0.1}), "");  // alpha < 0
  EXPECT_NE(check(TumViDs(), {1.5, 0.5}), "");     // xi beyond 1
  EXPECT_NE(check(TumViDs(), {std::nan(""), 0.5}), "");
  EXPECT_EQ(check(TumViEucm(), {0.63, 1.04}), "");
  EXPECT_NE(check(TumViEucm(), {0.63, 0.0}), "");  // beta must be positive
  EXPECT_NE(check(TumViEucm(), {1.2, 1.0}), "");
  CameraIntrinsics bad = TumViEucm();
  bad.coeffs = {0.5, -1.0};
  EXPECT_THROW(Camera{bad}, ConfigError);
}

TEST(UnifiedModels, ProjectionMatchesGeometricReferenceTo1e9) {
  for (const auto& k : AllModels()) {
    const Camera cam(k);
    int n = 0;
    for (const Vec3& p : SphereRays(400, 7)) {
      Vec2 uv;
      if (!cam.Project(p, &uv)) continue;
      const Vec2 ref = k.distortion == DistortionModel::kDoubleSphere ? ReferenceDs(k, p) : ReferenceEucm(k, p);
      EXPECT_NEAR((uv - ref).norm(), 0.0, 1e-9) << ToString(k.distortion) << " p " << p.transpose();
      ++n;
    }
    EXPECT_GT(n, 200) << ToString(k.distortion);
  }
}

TEST(UnifiedModels, DoubleSphereWithZeroXiEqualsExtendedUnifiedWithUnitBeta) {
  CameraIntrinsics ds = TumViDs(), eu = TumViDs();
  ds.coeffs = {0.0, 0.6};
  eu.distortion = DistortionModel::kExtendedUnified;
  eu.coeffs = {0.6, 1.0};
  const Camera a(ds), b(eu);
  for (const Vec3& p : SphereRays(100, 3)) {
    Vec2 ua, ub;
    const bool oka = a.Project(p, &ua), okb = b.Project(p, &ub);
    ASSERT_EQ(oka, okb) << p.transpose();
    if (oka) {
      EXPECT_LT((ua - ub).norm(), 1e-9);
    }
  }
}

TEST(UnifiedModels, ProjectJacobianMatchesNumeric) {
  for (const auto& k : AllModels()) {
    const Camera cam(k);
    int n = 0;
    for (const Vec3& p : SphereRays(200, 11)) {
      Vec2 uv;
      Mat23 J;
      if (!cam.Project(p, &uv, &J) || AngleToAxis(p) > cam.max_valid_theta() - 1e-3) continue;
      auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
        Vec2 o;
        EXPECT_TRUE(cam.Project(p + d, &o));
        return o;
      };
      const Eigen::MatrixXd Jn = NumericJacobian(f, 3, 1e-7 * p.norm());
      EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, Jn.norm()))
          << ToString(k.distortion) << " p " << p.transpose() << "\n" << J << "\nvs\n" << Jn;
      ++n;
    }
    EXPECT_GT(n, 100);
  }
}

TEST(UnifiedModels, DistortFromNormalizedJacobianMatchesNumeric) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (const auto& k : AllModels()) {
    const Camera cam(k);
    for (int i = 0; i < 40; ++i) {
      const Vec2 xy = i == 0 ? Vec2(0, 0) : Vec2(u(rng), u(rng));
      Vec2 uv;
      Mat2 J;
      ASSERT_TRUE(cam.DistortFromNormalized(xy, &uv, &J)) << xy.transpose();
      auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
        Vec2 o;
        EXPECT_TRUE(cam.DistortFromNormalized(xy + d, &o));
        return o;
      };
      const Eigen::MatrixXd Jn = NumericJacobian(f, 2, 1e-7);
      EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, Jn.norm())) << ToString(k.distortion);
    }
  }
}

// Every pixel of the image that unprojects must project back to itself; every ray the model
// projects must unproject back to itself (beyond 90 deg included).
TEST(UnifiedModels, RoundTripBelow1e6PixelOverValidRegion) {
  for (const auto& k : AllModels()) {
    const Camera cam(k);
    double worst = 0.0;
    int n = 0, beyond90 = 0;
    for (double v = 0.0; v <= cam.height() - 1; v += 3.0) {
      for (double u = 0.0; u <= cam.width() - 1; u += 3.0) {
        Vec3 b;
        if (!cam.Unproject(Vec2(u, v), &b)) continue;
        EXPECT_NEAR(b.norm(), 1.0, 1e-12);
        Vec2 uv2;
        ASSERT_TRUE(cam.Project(2.5 * b, &uv2)) << ToString(k.distortion) << " " << u << "," << v;
        worst = std::max(worst, (uv2 - Vec2(u, v)).norm());
        ++n;
        beyond90 += b.z() <= 0.0;
      }
    }
    EXPECT_GT(n, 0.7 * (cam.width() / 3) * (cam.height() / 3)) << ToString(k.distortion);
    EXPECT_LT(worst, 1e-6) << ToString(k.distortion);
    EXPECT_GT(beyond90, 0) << ToString(k.distortion);  // the image corners see past 90 deg
    for (const Vec3& p : SphereRays(300, 13)) {
      Vec2 uv;
      Vec3 b;
      if (!cam.Project(p, &uv) || AngleToAxis(p) > cam.max_valid_theta() - 1e-6) continue;
      ASSERT_TRUE(cam.Unproject(uv, &b)) << ToString(k.distortion) << " p " << p.transpose();
      EXPECT_LT((b - p.normalized()).norm(), 1e-9) << ToString(k.distortion) << " p " << p.transpose();
    }
  }
}

TEST(UnifiedModels, InvalidRaysAndPixelsAreRejected) {
  for (const auto& k : AllModels()) {
    const Camera cam(k);
    const double th = cam.max_valid_theta();
    ASSERT_GT(th, M_PI_2) << ToString(k.distortion);  // every one of these sees past 90 deg
    ASSERT_LT(th, M_PI);
    Vec2 uv;
    // Just inside and just outside the projection's valid angle, and straight backwards.
    EXPECT_TRUE(cam.Project(Vec3(std::sin(th - 1e-4), 0, std::cos(th - 1e-4)), &uv)) << ToString(k.distortion);
    EXPECT_FALSE(cam.Project(Vec3(std::sin(th + 1e-4), 0, std::cos(th + 1e-4)), &uv)) << ToString(k.distortion);
    EXPECT_FALSE(cam.Project(Vec3(0, 0, -1), &uv));
    EXPECT_FALSE(cam.Project(Vec3(0, 0, 0), &uv));
    EXPECT_FALSE(cam.Project(Vec3(std::nan(""), 0, 1), &uv));
    Vec3 b;
    EXPECT_FALSE(cam.Unproject(Vec2(std::nan(""), 3), &b));
    Vec2 xy;
    // A pixel whose ray is beyond 90 deg has a bearing but no normalized coordinates.
    ASSERT_TRUE(cam.Project(Vec3(1, 0, -0.05), &uv));
    EXPECT_TRUE(cam.Unproject(uv, &b));
    EXPECT_FALSE(cam.UndistortToNormalized(uv, &xy));
  }
  // alpha > 0.5: pixels beyond the unprojection radius 1 / sqrt(2 alpha - 1) fail.
  const Camera ds(TumViDs());
  const double r_max = 1.0 / std::sqrt(2.0 * TumViDs().coeffs[1] - 1.0);
  Vec3 b;
  EXPECT_FALSE(ds.Unproject(Vec2(TumViDs().cx + TumViDs().fx * r_max * 1.001, TumViDs().cy), &b));
  const CameraIntrinsics e = TumViEucm();
  const Camera eucm(e);
  const double re_max = 1.0 / std::sqrt(e.coeffs[1] * (2.0 * e.coeffs[0] - 1.0));
  EXPECT_FALSE(eucm.Unproject(Vec2(e.cx + e.fx * re_max * 1.001, e.cy), &b));
  EXPECT_FALSE(eucm.Unproject(Vec2(1e9, 1e9), &b));
}

}  // namespace
}  // namespace dkvins
