#include "camera/camera.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/error.h"
#include "support/numeric_diff.h"

namespace dkvins {
namespace {

using test::NumericJacobian;

CameraIntrinsics EurocCam0() { return CameraIntrinsics{}; }  // defaults are EuRoC V1 cam0

CameraIntrinsics TumViLike() {
  CameraIntrinsics k;
  k.width = 512;
  k.height = 512;
  k.fx = 190.978;
  k.fy = 190.973;
  k.cx = 254.932;
  k.cy = 256.897;
  k.distortion = DistortionModel::kEquidistant;
  k.coeffs = {0.0034, 0.0007, -0.0020, 0.0002};
  return k;
}

CameraIntrinsics Pinhole() {
  CameraIntrinsics k = EurocCam0();
  k.distortion = DistortionModel::kNone;
  k.coeffs.clear();
  return k;
}

std::vector<Vec3> TestPoints() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pts = {Vec3(0, 0, 1), Vec3(1e-9, -1e-9, 2), Vec3(0.3, -0.2, 1.5)};
  for (int i = 0; i < 50; ++i) pts.push_back(Vec3(u(rng), 0.7 * u(rng), 1.2 + u(rng)));
  return pts;
}

// Every pixel of a dense grid (corners included) must unproject and reproject to itself.
void ExpectGridRoundTrip(const Camera& cam, double step, double tol_px) {
  int n = 0;
  double worst = 0.0;
  for (double v = 0.0; v <= cam.height() - 1 + 1e-9; v += step) {
    for (double u = 0.0; u <= cam.width() - 1 + 1e-9; u += step) {
      const Vec2 uv(u, v);
      Vec3 b;
      ASSERT_TRUE(cam.Unproject(uv, &b)) << "pixel " << uv.transpose();
      EXPECT_NEAR(b.norm(), 1.0, 1e-12);
      Vec2 uv2;
      ASSERT_TRUE(cam.Project(3.0 * b, &uv2)) << "pixel " << uv.transpose();
      worst = std::max(worst, (uv2 - uv).norm());
      ++n;
    }
  }
  // corners exactly
  for (const Vec2& c : {Vec2(0, 0), Vec2(cam.width() - 1, 0), Vec2(0, cam.height() - 1),
                        Vec2(cam.width() - 1, cam.height() - 1)}) {
    Vec3 b;
    Vec2 uv2;
    ASSERT_TRUE(cam.Unproject(c, &b)) << c.transpose();
    ASSERT_TRUE(cam.Project(b, &uv2));
    worst = std::max(worst, (uv2 - c).norm());
  }
  EXPECT_GT(n, 100);
  EXPECT_LT(worst, tol_px);
}

TEST(DistortionModel, ParseAndPrint) {
  EXPECT_EQ(ParseDistortionModel("radtan"), DistortionModel::kRadialTangential);
  EXPECT_EQ(ParseDistortionModel("radial-tangential"), DistortionModel::kRadialTangential);
  EXPECT_EQ(ParseDistortionModel("equidistant"), DistortionModel::kEquidistant);
  EXPECT_EQ(ParseDistortionModel("Kannala-Brandt"), DistortionModel::kEquidistant);
  EXPECT_EQ(ParseDistortionModel("fisheye"), DistortionModel::kEquidistant);
  EXPECT_EQ(ParseDistortionModel("none"), DistortionModel::kNone);
  for (auto m : {DistortionModel::kNone, DistortionModel::kRadialTangential, DistortionModel::kEquidistant})
    EXPECT_EQ(ParseDistortionModel(ToString(m)), m);
  EXPECT_THROW(ParseDistortionModel("omni"), ConfigError);
  try {
    ParseDistortionModel("omni");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("omni"), std::string::npos);
  }
}

TEST(CameraIntrinsics, CheckAcceptsRealCalibrations) {
  EXPECT_EQ(EurocCam0().Check(), "");
  EXPECT_EQ(TumViLike().Check(), "");
  EXPECT_EQ(Pinhole().Check(), "");
}

TEST(CameraIntrinsics, CheckRejectsBadIntrinsics) {
  auto bad = [](auto mutate) {
    CameraIntrinsics k = EurocCam0();
    mutate(k);
    return k.Check();
  };
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.fx = 0; }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.fy = -3; }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.fx = std::nan(""); }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.width = 0; }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.height = -1; }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.cx = 2000; }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.cy = std::numeric_limits<double>::infinity(); }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.coeffs.pop_back(); }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.coeffs[1] = std::nan(""); }), "");
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.distortion = DistortionModel::kNone; }), "");  // 4 coeffs
  // radial distortion that folds over well inside the image
  EXPECT_NE(bad([](CameraIntrinsics& k) { k.coeffs = {-3.0, 0.0, 0.0, 0.0}; }), "");
  CameraIntrinsics k = TumViLike();
  k.coeffs = {-2.0, 0.0, 0.0, 0.0};  // theta_d folds at ~0.33 rad
  EXPECT_NE(k.Check(), "");
  k = EurocCam0();
  k.fx = -1;
  EXPECT_THROW(Camera{k}, ConfigError);
}

// Rolling shutter: the stamp is the centre row's time; rows above it earlier, below it later.
TEST(CameraCalibration, RowTimeOffsetIsZeroAtTheCentreRowAndLinearInTheRow) {
  CameraCalibration c;  // EuRoC cam0: 480 rows
  EXPECT_FALSE(c.rolling_shutter());
  EXPECT_EQ(c.RowTimeOffsetS(0.0), 0.0);
  EXPECT_EQ(c.RowTimeOffsetS(479.0), 0.0);
  c.line_delay_s = 3e-5;
  EXPECT_TRUE(c.rolling_shutter());
  EXPECT_DOUBLE_EQ(c.RowTimeOffsetS(239.5), 0.0);
  EXPECT_DOUBLE_EQ(c.RowTimeOffsetS(0.0), -239.5 * 3e-5);
  EXPECT_DOUBLE_EQ(c.RowTimeOffsetS(479.0), 239.5 * 3e-5);
  EXPECT_DOUBLE_EQ(c.RowTimeOffsetS(340.0) - c.RowTimeOffsetS(100.0), 240.0 * 3e-5);
}

TEST(Camera, KMatrixAndInImage) {
  const Camera cam;
  EXPECT_DOUBLE_EQ(cam.K()(0, 0), 458.654);
  EXPECT_DOUBLE_EQ(cam.K()(1, 2), 248.375);
  EXPECT_DOUBLE_EQ(cam.K()(2, 2), 1.0);
  EXPECT_TRUE(cam.InImage(Vec2(0, 0)));
  EXPECT_TRUE(cam.InImage(Vec2(751, 479)));
  EXPECT_FALSE(cam.InImage(Vec2(751.5, 10)));
  EXPECT_FALSE(cam.InImage(Vec2(-0.1, 10)));
  EXPECT_FALSE(cam.InImage(Vec2(5, 5), 10.0));
}

TEST(Camera, ProjectRejectsPointsBehind) {
  for (const auto& k : {EurocCam0(), Pinhole()}) {
    const Camera cam(k);
    Vec2 uv;
    EXPECT_FALSE(cam.Project(Vec3(0.1, 0.1, -1.0), &uv));
    EXPECT_FALSE(cam.Project(Vec3(0.1, 0.1, 0.0), &uv));
    EXPECT_FALSE(cam.Project(Vec3(std::nan(""), 0.1, 1.0), &uv));
  }
  // The fisheye sees slightly past 90 deg but not straight backwards.
  const Camera fish(TumViLike());
  Vec2 uv;
  EXPECT_TRUE(fish.Project(Vec3(1.0, 0.0, -0.05), &uv));
  EXPECT_FALSE(fish.Project(Vec3(0.0, 0.0, -1.0), &uv));
}

TEST(Camera, RadTanRoundTripWholeEurocImage) { ExpectGridRoundTrip(Camera(EurocCam0()), 4.0, 1e-6); }
TEST(Camera, EquidistantRoundTripWholeTumViImage) { ExpectGridRoundTrip(Camera(TumViLike()), 4.0, 1e-6); }
TEST(Camera, PinholeRoundTrip) { ExpectGridRoundTrip(Camera(Pinhole()), 8.0, 1e-9); }

TEST(Camera, UndistortMatchesDistortInverse) {
  for (const auto& k : {EurocCam0(), TumViLike(), Pinhole()}) {
    const Camera cam(k);
    for (double u = 0; u < cam.width(); u += 37.3) {
      for (double v = 0; v < cam.height(); v += 29.1) {
        Vec2 xy, uv2;
        if (!cam.UndistortToNormalized(Vec2(u, v), &xy)) {
          // only the fisheye may have pixels beyond 90 deg (no normalized coordinates)
          ASSERT_EQ(k.distortion, DistortionModel::kEquidistant);
          Vec3 b;
          ASSERT_TRUE(cam.Unproject(Vec2(u, v), &b));
          EXPECT_LE(b.z(), 1e-6);
          continue;
        }
        ASSERT_TRUE(cam.DistortFromNormalized(xy, &uv2));
        EXPECT_LT((uv2 - Vec2(u, v)).norm(), 1e-6);
      }
    }
  }
}

// Pixels far outside the image (beyond the fold of the radial polynomial, or beyond the fisheye's
// valid angle) fail cleanly instead of returning garbage.
TEST(Camera, UnprojectFailsCleanlyOutsideValidRange) {
  CameraIntrinsics k = EurocCam0();
  k.coeffs = {-0.6, 0.0, 0.0, 0.0};  // r_d(r) = r - 0.6 r^3 peaks at r = 0.745, r_d = 0.497
  k.cx = 376;
  k.cy = 240;
  k.fx = k.fy = 1200;  // inscribed corner at distorted radius 0.37 < 0.497: valid
  ASSERT_EQ(k.Check(), "");
  const Camera cam(k);
  EXPECT_NEAR(cam.max_valid_r2(), 1.0 / 1.8, 1e-12);
  Vec2 xy;
  Vec3 b;
  EXPECT_FALSE(cam.UndistortToNormalized(Vec2(376 + 1200 * 0.55, 240), &xy));
  EXPECT_FALSE(cam.Unproject(Vec2(376 + 1200 * 0.55, 240), &b));
  EXPECT_TRUE(cam.UndistortToNormalized(Vec2(376 + 1200 * 0.45, 240), &xy));
  Vec2 uv;
  EXPECT_FALSE(cam.DistortFromNormalized(Vec2(0.8, 0.0), &uv));  // beyond the fold
  EXPECT_FALSE(cam.UndistortToNormalized(Vec2(std::nan(""), 3), &xy));

  const Camera fish(TumViLike());
  EXPECT_FALSE(fish.Unproject(Vec2(254.9 + 190.978 * 4.0, 256.9), &b));  // theta_d = 4 rad > theta_d(pi)
  EXPECT_FALSE(Camera(EurocCam0()).Unproject(Vec2(1e9, 1e9), &b));
}

template <typename F>
void CheckProjectJacobian(const Camera& cam, const std::vector<Vec3>& pts, F&& fail_msg) {
  for (const Vec3& p : pts) {
    Vec2 uv;
    Mat23 J;
    if (!cam.Project(p, &uv, &J)) continue;
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      Vec2 o;
      EXPECT_TRUE(cam.Project(p + d, &o));
      return o;
    };
    const Eigen::MatrixXd Jn = NumericJacobian(f, 3, 1e-7);
    EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, Jn.norm())) << fail_msg() << " p=" << p.transpose() << "\n"
                                                               << J << "\nvs\n" << Jn;
  }
}

TEST(Camera, ProjectJacobianMatchesNumeric) {
  std::vector<Vec3> pts = TestPoints();
  for (const auto& k : {EurocCam0(), TumViLike(), Pinhole()}) {
    const Camera cam(k);
    CheckProjectJacobian(cam, pts, [&] { return ToString(k.distortion); });
  }
  // fisheye rays past 90 deg
  CheckProjectJacobian(Camera(TumViLike()), {Vec3(1.0, 0.2, -0.1), Vec3(-0.5, 1.0, 0.0), Vec3(0.2, 0.1, 0.05)},
                       [] { return "wide"; });
}

TEST(Camera, DistortJacobianMatchesNumeric) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (const auto& k : {EurocCam0(), TumViLike(), Pinhole()}) {
    const Camera cam(k);
    for (int i = 0; i < 40; ++i) {
      const Vec2 xy = i == 0 ? Vec2(0, 0) : Vec2(u(rng), 0.7 * u(rng));
      Vec2 uv;
      Mat2 J;
      ASSERT_TRUE(cam.DistortFromNormalized(xy, &uv, &J));
      auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
        Vec2 o;
        EXPECT_TRUE(cam.DistortFromNormalized(xy + d, &o));
        return o;
      };
      const Eigen::MatrixXd Jn = NumericJacobian(f, 2, 1e-7);
      EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, Jn.norm())) << ToString(k.distortion) << " xy "
                                                                 << xy.transpose();
    }
  }
}

std::vector<cv::Point3d> ToCv(const std::vector<Vec3>& pts) {
  std::vector<cv::Point3d> out;
  for (const Vec3& p : pts) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

TEST(Camera, RadTanAgreesWithOpenCvProjectPoints) {
  const CameraIntrinsics k = EurocCam0();
  const Camera cam(k);
  const std::vector<Vec3> pts = TestPoints();
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 4) << k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3]);
  std::vector<cv::Point2d> ref;
  cv::projectPoints(ToCv(pts), cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, ref);
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec2 uv;
    ASSERT_TRUE(cam.Project(pts[i], &uv));
    EXPECT_NEAR(uv.x(), ref[i].x, 1e-8);
    EXPECT_NEAR(uv.y(), ref[i].y, 1e-8);
  }
  // and undistortion agrees with cv::undistortPoints near the corners too
  std::vector<cv::Point2d> px = {{0, 0}, {751, 479}, {400, 100}, {10, 470}}, und;
  cv::undistortPoints(px, und, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-14));
  for (size_t i = 0; i < px.size(); ++i) {
    Vec2 xy;
    ASSERT_TRUE(cam.UndistortToNormalized(Vec2(px[i].x, px[i].y), &xy));
    EXPECT_NEAR(xy.x(), und[i].x, 1e-6);
    EXPECT_NEAR(xy.y(), und[i].y, 1e-6);
  }
}

TEST(Camera, EquidistantAgreesWithOpenCvFisheye) {
  const CameraIntrinsics k = TumViLike();
  const Camera cam(k);
  const std::vector<Vec3> pts = TestPoints();
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Vec4d D(k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3]);
  std::vector<cv::Point2d> ref;
  cv::fisheye::projectPoints(ToCv(pts), ref, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec2 uv;
    ASSERT_TRUE(cam.Project(pts[i], &uv));
    EXPECT_NEAR(uv.x(), ref[i].x, 1e-8) << i;
    EXPECT_NEAR(uv.y(), ref[i].y, 1e-8) << i;
  }
}

}  // namespace
}  // namespace dkvins
