// Stereo disparity of the trackers on rendered images with known geometry: every stereo match
// (uv0 in cam0, uv1 in cam1) is compared with the true correspondence of uv0, found by casting
// its ray into the simulator's scene and projecting the hit into cam1. A bias along the
// epipolar line is a depth bias (at EuRoC's 0.11 m baseline, 0.1 px at 3 m is 0.6 % of depth)
// that stereo + IMU odometry turns into a scale error, which no loop closure corrects.
// The epipolar check of the tracker cannot see it (it measures the distance *to* the line).
// DKVINS_STEREO_DEBUG=1 prints per-frame statistics.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "frontend/tracker.h"
#include "learned/test_models.h"
#include "io/euroc_calibration.h"
#include "sim/motion_model.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace dkvins::learned {
namespace {

struct DisparityStats {
  int matches = 0;
  double median_along_px = 0;  // signed error along the epipolar direction (+: larger disparity)
  double median_abs_along_px = 0;
  double median_across_px = 0;  // signed error across it
};

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Frames of the simulated `loop` trajectory (seed 3, as scripts/bench_loop.sh), 1 s apart.
DisparityStats Measure(const frontend::FrontendOptions& o, int frames) {
  sim::SimOptions so;
  so.trajectory = sim::TrajectoryKind::kLoop;
  so.seed = 3;
  const sim::MotionModel motion(so);
  const sim::Scene scene = sim::Scene::MakeRoom(so.seed, so.texel_size_m);
  const auto cams = io::EurocStereoRig();
  const sim::Renderer r0(scene, cams[0].camera), r1(scene, cams[1].camera);
  auto tracker = frontend::MakeTracker(o, cams[0], &cams[1]);
  std::vector<double> along, across;
  for (int k = 0; k < frames; ++k) {
    const double t = 2.0 + 1.0 * k;
    const SE3 T_W_B = motion.State(t).T_W_B;
    const SE3 T_W_C0 = T_W_B * cams[0].T_B_C, T_W_C1 = T_W_B * cams[1].T_B_C;
    cv::Mat img[2];
    for (int c = 0; c < 2; ++c) {
      std::vector<float> ideal;
      (c == 0 ? r0 : r1).Render(c == 0 ? T_W_C0 : T_W_C1, &ideal);
      std::vector<std::uint8_t> px = sim::ApplySensorModel(ideal, 1.0, so.image_noise_sigma, 0.0, 100 * k + c);
      img[c] = cv::Mat(r0.height(), r0.width(), CV_8UC1, px.data()).clone();
    }
    tracker->Reset();  // each frame on its own: only its stereo matches matter
    const FeatureFrame ff = tracker->Track(static_cast<Timestamp>(1e9 * t), img[0], img[1]);
    std::vector<double> frame_along;
    for (const auto& f : ff.features) {
      if (!f.has_right) continue;
      Vec3 bearing;
      if (!cams[0].camera.Unproject(f.uv0, &bearing)) continue;
      sim::RayHit hit;
      if (!scene.Raycast(T_W_C0.t(), T_W_C0.R() * bearing.normalized(), &hit)) continue;
      Vec2 uv1_true;
      if (!cams[1].camera.Project(T_W_C1.Inverse() * hit.p, &uv1_true)) continue;
      // Epipolar direction at uv1_true: where a point of the same ray moves when it comes closer.
      Vec2 uv1_near;
      const Vec3 p_near = T_W_C0.t() + 0.8 * (hit.p - T_W_C0.t());
      if (!cams[1].camera.Project(T_W_C1.Inverse() * p_near, &uv1_near)) continue;
      const Vec2 dir = (uv1_near - uv1_true).normalized();  // direction of growing disparity
      const Vec2 e = f.uv1 - uv1_true;
      along.push_back(e.dot(dir));
      across.push_back(e.x() * dir.y() - e.y() * dir.x());
      frame_along.push_back(along.back());
    }
    if (std::getenv("DKVINS_STEREO_DEBUG"))
      std::cout << o.tracker << " t=" << t << " stereo " << frame_along.size() << " median along "
                << Median(frame_along) << " px\n";
  }
  DisparityStats s;
  s.matches = static_cast<int>(along.size());
  s.median_along_px = Median(along);
  std::vector<double> abs_along(along.size());
  std::transform(along.begin(), along.end(), abs_along.begin(), [](double x) { return std::abs(x); });
  s.median_abs_along_px = Median(abs_along);
  s.median_across_px = Median(across);
  std::cout << o.tracker << (o.learned.variant.empty() ? "" : "-" + o.learned.variant) << ": " << s.matches
            << " stereo matches, error along the epipolar line median " << s.median_along_px << " px (|.| "
            << s.median_abs_along_px << "), across " << s.median_across_px << " px\n";
  return s;
}

TEST(StereoSimDepth, KltDisparityIsUnbiased) {
  frontend::FrontendOptions o;
  o.tracker = "klt";
  const DisparityStats s = Measure(o, 6);
  ASSERT_GT(s.matches, 300);
  EXPECT_LT(std::abs(s.median_along_px), 0.02);  // measured 0.001
  EXPECT_LT(s.median_abs_along_px, 0.05);        // measured 0.038
}

// Stereo statistics of a learned tracker without and with frontend.refine_lk (defaults:
// window 21, at most 4 px); false (test skipped) when the model is not built.
bool RawAndRefined(const std::string& tracker, const std::string& variant, const std::string& model_file,
                   DisparityStats* raw, DisparityStats* lk) {
  if (test::BuiltModel(model_file).empty()) return false;
  frontend::FrontendOptions o;
  o.tracker = tracker;
  o.learned.variant = variant;
  o.learned.model_dir = (test::BinaryDir() / "models").string();
  *raw = Measure(o, 6);
  o.refine_lk = true;
  *lk = Measure(o, 6);
  EXPECT_GT(raw->matches, 300);
  EXPECT_GE(lk->matches, raw->matches * 95 / 100);  // refinement keeps nearly every match
  return true;
}

// Bounds are regression guards just above the measured values (2026-12-13).
TEST(StereoSimDepth, AlikedT16WithAndWithoutLkRefinement) {
  DisparityStats raw, lk;
  if (!RawAndRefined("aliked", "t16", "aliked-t16.pt", &raw, &lk)) GTEST_SKIP() << "models/aliked-t16.pt not built";
  EXPECT_LT(std::abs(raw.median_along_px), 0.02);  // measured 0.005: no bias, but noisier than KLT
  EXPECT_LT(raw.median_abs_along_px, 0.11);        // measured 0.089
  EXPECT_LT(std::abs(lk.median_along_px), 0.02);   // measured 0.000
  EXPECT_LT(lk.median_abs_along_px, 0.065);        // measured 0.055
}

TEST(StereoSimDepth, XfeatWithAndWithoutLkRefinement) {
  DisparityStats raw, lk;
  if (!RawAndRefined("xfeat", "", "xfeat.pt", &raw, &lk)) GTEST_SKIP() << "models/xfeat.pt not built";
  // XFeat's detections do not repeat to the pixel: many stereo matches pair a keypoint with a
  // neighbour along the epipolar line (measured median error 0.67 px, median |error| 1.9 px).
  EXPECT_GT(raw.median_abs_along_px, 1.0);
  EXPECT_LT(std::abs(lk.median_along_px), 0.12);  // measured 0.077
  EXPECT_LT(lk.median_abs_along_px, 0.3);         // measured 0.229
}

}  // namespace
}  // namespace dkvins::learned
