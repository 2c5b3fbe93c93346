#include "sim/renderer.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "io/euroc_calibration.h"
#include "sim/motion_model.h"
#include "sim/scene.h"

namespace dkvins::sim {
namespace {

float BilinearAt(const std::vector<float>& img, int w, const Vec2& uv) {
  const int x = static_cast<int>(std::floor(uv.x())), y = static_cast<int>(std::floor(uv.y()));
  const double ax = uv.x() - x, ay = uv.y() - y;
  auto at = [&](int xx, int yy) { return img[static_cast<size_t>(yy) * w + xx]; };
  return static_cast<float>((1 - ay) * ((1 - ax) * at(x, y) + ax * at(x + 1, y)) +
                            ay * ((1 - ax) * at(x, y + 1) + ax * at(x + 1, y + 1)));
}

TEST(Scene, RaycastHitsKnownSurfaces) {
  const Scene s = Scene::MakeRoomConstant();
  RayHit h;
  ASSERT_TRUE(s.Raycast(Vec3(0, 0, 1.5), Vec3(1, 0, 0), &h));
  EXPECT_NEAR(h.t, 3.0, 1e-12);
  EXPECT_EQ(h.face, 1);  // room +x wall
  ASSERT_TRUE(s.Raycast(Vec3(0, 0, 1.5), Vec3(0, 0, -1), &h));
  EXPECT_NEAR(h.t, 1.05, 1e-12);  // top of the low box in the middle (box 4, +z face)
  EXPECT_EQ(h.face, 6 + 6 * 4 + 2 * 2 + 1);
  EXPECT_NEAR(h.p.z(), 0.45, 1e-12);
  ASSERT_TRUE(s.Raycast(Vec3(0, -0.2, 0.8), Vec3(1, 0, 0), &h));
  EXPECT_NEAR(h.t, 2.2, 1e-12);  // cabinet at +x, its -x face
  EXPECT_EQ(h.face, 6 + 0 + 0);
  EXPECT_TRUE(s.Visible(Vec3(0, 0, 1.5), Vec3(3, 1.5, 1.5)));
  EXPECT_FALSE(s.Visible(Vec3(0, -0.2, 0.8), Vec3(3, -0.2, 0.8)));  // behind the cabinet
}

TEST(Scene, SampledPointsLieOnTheirFaces) {
  const Scene s = Scene::MakeRoomConstant();
  std::mt19937_64 rng(3);
  std::vector<Vec3> p;
  std::vector<int> f;
  s.SamplePoints(500, &rng, &p, &f);
  ASSERT_EQ(p.size(), 500u);
  for (size_t i = 0; i < p.size(); ++i) {
    const Face& face = s.faces()[f[i]];
    EXPECT_DOUBLE_EQ(p[i](face.axis), face.offset);
  }
}

// Project random scene points with the pose and calibration; the rendered image must show the
// scene texture there. A pose off by 1 cm must not.
TEST(Renderer, ProjectedScenePointsShowTheirTexture) {
  const Scene scene = Scene::MakeRoom(4, 0.005);
  const CameraCalibration cal = io::EurocCam0();
  const Renderer r(scene, cal.camera);
  const MotionModel m(TrajectoryKind::kEasy, 40.0, 4);
  std::mt19937_64 rng(11);
  double sum = 0, sum_shift = 0, sum_edge = 0;
  int n = 0, n_edge = 0;
  for (double t : {3.0, 11.0, 23.0}) {
    const SE3 T_W_C = m.State(t).T_W_B * cal.T_B_C;
    std::vector<float> img;
    r.Render(T_W_C, &img);
    const SE3 T_shift = T_W_C * SE3(Quat::Identity(), Vec3(0.01, 0.0, 0.0));
    std::vector<float> img_shift;
    r.Render(T_shift, &img_shift);
    std::vector<Vec3> pts;
    std::vector<int> faces;
    scene.SamplePoints(20000, &rng, &pts, &faces);
    for (size_t i = 0; i < pts.size(); ++i) {
      const Vec3 p_C = T_W_C.Inverse() * pts[i];
      Vec2 uv;
      if (p_C.z() < 0.3 || !cal.camera.Project(p_C, &uv) || !cal.camera.InImage(uv, 2.0)) continue;
      if (!scene.Visible(T_W_C.t(), pts[i])) continue;
      // Level-0 texture, against the (filtered) rendering; only where the pixel is finer than ~2 texels.
      if (p_C.norm() > 2.0) continue;
      const double tex = scene.Intensity(faces[i], pts[i]);
      const double d = std::abs(BilinearAt(img, r.width(), uv) - tex);
      sum += d;
      sum_shift += std::abs(BilinearAt(img_shift, r.width(), uv) - tex);
      ++n;
      const double radius = (uv - Vec2(cal.camera.intrinsics().cx, cal.camera.intrinsics().cy)).norm();
      if (radius > 250.0) sum_edge += d, ++n_edge;  // strongly distorted part of the image
    }
  }
  ASSERT_GT(n, 500);
  ASSERT_GT(n_edge, 30);
  const double mean = sum / n, mean_shift = sum_shift / n, mean_edge = sum_edge / n_edge;
  std::cout << "points " << n << " (edge " << n_edge << "): mean |rendered - texture| " << mean << ", edge "
            << mean_edge << ", with a 1 cm pose error " << mean_shift << "\n";
  EXPECT_LT(mean, 4.0);
  EXPECT_LT(mean_edge, 6.0);
  EXPECT_GT(mean_shift, 3.0 * mean);
}

TEST(Renderer, ConstantSceneGivesFaceValuesAndBlackInvalidPixels) {
  const Scene scene = Scene::MakeRoomConstant();
  const CameraCalibration cal = io::EurocCam1();
  const Renderer r(scene, cal.camera);
  const SE3 T_W_C = MotionModel(TrajectoryKind::kLoop, 40.0, 1).State(7.0).T_W_B * cal.T_B_C;
  std::vector<float> img;
  r.Render(T_W_C, &img);
  ASSERT_EQ(img.size(), 752u * 480u);
  int checked = 0;
  for (int v = 0; v < 480; v += 17)
    for (int u = 0; u < 752; u += 13) {
      Vec3 b;
      ASSERT_TRUE(cal.camera.Unproject(Vec2(u, v), &b));
      RayHit h;
      ASSERT_TRUE(scene.Raycast(T_W_C.t(), T_W_C.R() * b.normalized(), &h));
      EXPECT_FLOAT_EQ(img[static_cast<size_t>(v) * 752 + u], 40.0f + 20.0f * h.face);
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

TEST(Renderer, SensorModelIsDeterministicAndHasTheRequestedNoise) {
  std::vector<float> ideal(100000, 100.0f);
  const auto a = ApplySensorModel(ideal, 1.0, 3.0, 0.0, 42), b = ApplySensorModel(ideal, 1.0, 3.0, 0.0, 42);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, ApplySensorModel(ideal, 1.0, 3.0, 0.0, 43));
  double s = 0, s2 = 0;
  for (auto v : a) s += v, s2 += static_cast<double>(v) * v;
  const double mean = s / a.size(), sd = std::sqrt(s2 / a.size() - mean * mean);
  EXPECT_NEAR(mean, 100.0, 0.1);
  EXPECT_NEAR(sd, std::sqrt(9.0 + 1.0 / 12.0), 0.1);  // + rounding
  const auto dark = ApplySensorModel(ideal, 0.25, 0.0, 0.0, 1);
  EXPECT_EQ(dark[0], 25);
}

}  // namespace
}  // namespace dkvins::sim
