// KLT on a rendered double-sphere stereo pair (TUM-VI's 512x512 fisheye, sim/sim_cameras.h):
// every stereo match agrees with the scene's ground truth, also for rays far off the axis,
// where the normalized-plane epipolar distance would stretch (the fisheye pair uses the
// angular check, frontend/epipolar.h).
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "frontend/klt_tracker.h"
#include "io/euroc_dataset.h"
#include "sim/euroc_writer.h"
#include "sim/motion_model.h"
#include "sim/scene.h"
#include "support/test_paths.h"

namespace dkvins {
namespace {

TEST(KltFisheye, DoubleSphereStereoMatchesAgreeWithTheSceneOutTo80Degrees) {
  sim::SimOptions so;
  so.duration_s = 0.2;
  so.static_s = 0.1;
  so.blend_s = 0.05;
  so.threads = 2;
  so.progress = false;
  so.camera = sim::SimCamera::kDoubleSphere;
  so.DisableNoise();
  const auto dir = test::ScratchDir();
  sim::WriteEurocSequence(so, dir.string());
  const EurocDataset ds = EurocDataset::Open(dir.string());
  const auto& cams = ds.cameras();
  ASSERT_EQ(cams.size(), 2u);
  const cv::Mat left = cv::imread(ds.frames()[0].left_path, cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(ds.frames()[0].right_path, cv::IMREAD_GRAYSCALE);

  FrontendOptions o;
  o.max_features = 300;
  o.min_distance = 15;
  KltTracker tracker(o, cams[0], &cams[1]);
  const FeatureFrame f = tracker.Track(ds.frames()[0].t, left, right);

  // Ground truth: the scene point the left ray hits, projected into the right camera.
  const sim::Scene scene = sim::Scene::MakeRoom(so.seed, so.texel_size_m);
  const SE3 T_W_B = sim::MotionModel(so).State(0.0).T_W_B;
  const SE3 T_W_C0 = T_W_B * cams[0].T_B_C, T_W_C1 = T_W_B * cams[1].T_B_C;
  int matched = 0, wide = 0, wide_off = 0;
  double widest = 0.0;
  std::vector<double> errors;
  for (const TrackedFeature& t : f.features) {
    if (!t.has_right) continue;
    Vec3 b0;
    ASSERT_TRUE(cams[0].camera.Unproject(t.uv0, &b0));
    sim::RayHit hit;
    if (!scene.Raycast(T_W_C0.t(), T_W_C0.R() * b0, &hit)) continue;
    Vec2 uv1;
    if (!cams[1].camera.Project(T_W_C1.Inverse() * hit.p, &uv1)) continue;
    const double angle = std::acos(std::clamp(b0.z(), -1.0, 1.0)) * 180.0 / M_PI;
    ++matched;
    const double e = (uv1 - t.uv1).norm();
    errors.push_back(e);
    widest = std::max(widest, angle);
    wide += angle > 60.0;
    wide_off += angle > 60.0 && e > 1.0;
  }
  // Measured: 273 matches, 116 beyond 60 deg (widest 89.8), median 0.11 px; 2 off by more than
  // 1 px (a look-alike at 46 deg, 1.2 px on a near object at 70 deg).
  std::sort(errors.begin(), errors.end());
  ASSERT_GT(matched, 100);
  const double median = errors[errors.size() / 2], p97 = errors[errors.size() * 97 / 100];
  EXPECT_GT(wide, 30) << "too few stereo matches beyond 60 deg";
  EXPECT_GT(widest, 80.0);
  EXPECT_LT(median, 0.2);
  EXPECT_LT(p97, 1.0);
  EXPECT_LE(wide_off, wide / 20) << "stereo matches beyond 60 deg off the ground truth by > 1 px";
  std::printf("%d stereo matches (%d beyond 60 deg, widest %.1f deg): median %.3f px, 97th percentile %.3f px\n",
              matched, wide, widest, median, p97);
}

}  // namespace
}  // namespace dkvins
