// KLT on a rendered double-sphere stereo pair (TUM-VI's 512x512 fisheye, sim/sim_cameras.h):
// every stereo match agrees with the scene's ground truth, also for rays far off the axis,
// where the normalized-plane epipolar distance would stretch (the fisheye pair uses the
// angular check, frontend/epipolar.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "frontend/klt_tracker.h"
#include "frontend/tracker.h"
#include "frontend/ray_angle_mask.h"
#include "io/euroc_dataset.h"
#include "sim/euroc_writer.h"
#include "sim/motion_model.h"
#include "sim/scene.h"
#include "sim/sim_cameras.h"
#include "support/test_paths.h"

namespace dkvins::frontend {
namespace {

sim::SimOptions FirstPairOptions() {
  sim::SimOptions so;
  so.duration_s = 0.2;
  so.static_s = 0.1;
  so.blend_s = 0.05;
  so.threads = 2;
  so.progress = false;
  so.camera = sim::SimCamera::kDoubleSphere;
  so.DisableNoise();
  return so;
}

// The first stereo pair of the rendered double-sphere sequence, rendered once per process.
struct FirstPair {
  std::vector<CameraCalibration> cams;
  Timestamp t = 0;
  cv::Mat left, right;
};

const FirstPair& RenderedFirstPair() {
  static const FirstPair pair = [] {
    const auto dir = test::ScratchDir();
    sim::WriteEurocSequence(FirstPairOptions(), dir.string());
    const io::EurocDataset ds = io::EurocDataset::Open(dir.string());
    FirstPair p;
    p.cams = ds.cameras();
    p.t = ds.frames()[0].t;
    p.left = cv::imread(ds.frames()[0].left_path, cv::IMREAD_GRAYSCALE);
    p.right = cv::imread(ds.frames()[0].right_path, cv::IMREAD_GRAYSCALE);
    return p;
  }();
  return pair;
}

TEST(KltFisheye, DoubleSphereStereoMatchesAgreeWithTheSceneOutTo80Degrees) {
  const sim::SimOptions so = FirstPairOptions();
  const FirstPair& pair = RenderedFirstPair();
  const auto& cams = pair.cams;
  ASSERT_EQ(cams.size(), 2u);
  const cv::Mat& left = pair.left;
  const cv::Mat& right = pair.right;

  FrontendOptions o;
  o.max_features = 300;
  o.min_distance = 15;
  KltTracker tracker(o, cams[0], &cams[1]);
  const FeatureFrame f = tracker.Track(pair.t, left, right);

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
  // Measured: 290 matches, 127 beyond 60 deg (widest 89.8), median 0.11 px (273 / 116 before the
  // detection mask, ray_angle_mask.h); 2 off by more than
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

// frontend.max_ray_angle_deg 60 (configs/tumvi): the 60 deg cone is 48 % of the 512x512 image.
// Corners are detected only there (ray_angle_mask.h), so the first frame gets its whole budget;
// detected over the whole image and filtered afterwards it kept 84 of 150.
TEST(KltFisheye, FirstFrameDetectsItsWholeBudgetInsideA60DegreeCone) {
  const FirstPair& pair = RenderedFirstPair();
  FrontendOptions o;
  o.max_features = 150;
  o.min_distance = 15;
  o.max_ray_angle_deg = 60.0;
  KltTracker tracker(o, pair.cams[0], &pair.cams[1]);
  const FeatureFrame f = tracker.Track(pair.t, pair.left, pair.right);
  double widest = 0.0;
  for (const TrackedFeature& t : f.features) {
    Vec3 b;
    ASSERT_TRUE(pair.cams[0].camera.Unproject(t.uv0, &b));
    widest = std::max(widest, std::acos(std::clamp(b.z(), -1.0, 1.0)) * 180.0 / M_PI);
  }
  std::printf("%zu features within %.1f deg\n", f.features.size(), widest);
  EXPECT_GE(f.features.size(), 140u);
  EXPECT_LE(widest, 60.0 + 1e-6);
}

// The matching trackers (ORB here; the learned ones share the code) pass the same mask to their
// extractor, so they spend their whole keypoint budget inside the cone (without it ORB's keypoints
// reach the image corners, rays past 90 deg, and those outside the cone are dropped afterwards).
TEST(MatchingFisheye, OrbKeypointsAreExtractedOnlyInsideA60DegreeCone) {
  const FirstPair& pair = RenderedFirstPair();
  FrontendOptions o;
  o.tracker = "orb";
  o.max_features = 150;
  o.max_ray_angle_deg = 60.0;
  const std::unique_ptr<Tracker> tracker = MakeTracker(o, pair.cams[0], &pair.cams[1]);
  const FeatureFrame f = tracker->Track(pair.t, pair.left, pair.right);
  const std::shared_ptr<const ExtractedFeatures> kps = tracker->LastLeftFeatures();
  ASSERT_NE(kps, nullptr);
  double widest = 0.0;
  for (const cv::KeyPoint& k : kps->keypoints) {
    Vec3 b;
    ASSERT_TRUE(pair.cams[0].camera.Unproject(Vec2(k.pt.x, k.pt.y), &b));
    widest = std::max(widest, std::acos(std::clamp(b.z(), -1.0, 1.0)) * 180.0 / M_PI);
  }
  std::printf("%d keypoints within %.1f deg, %zu tracks\n", kps->size(), widest, f.features.size());
  EXPECT_EQ(kps->size(), o.match_candidates);
  EXPECT_GT(f.features.size(), 0u);
  EXPECT_LE(widest, 60.0 + 0.5);  // keypoints of coarser ORB levels sit up to a pixel off their mask pixel
}

// The mask is the ray cone: at 60 deg on TUM-VI's equidistant lens a disk of f * theta_d(60 deg)
// ~ 200 px around the principal point; pinhole lenses at the default 90 deg need none.
TEST(RayAngleMask, FisheyeMaskIsTheRayConeAndPinholeNeedsNone) {
  EXPECT_FALSE(NeedsRayAngleMask(Camera(), 90.0));
  EXPECT_TRUE(NeedsRayAngleMask(Camera(), 60.0));
  const Camera kb4 = sim::SimStereoRig(sim::SimCamera::kKannalaBrandt)[0].camera;
  ASSERT_TRUE(NeedsRayAngleMask(kb4, 90.0));
  const cv::Mat mask = RayAngleMask(kb4, RayToNormalized(60.0), 2);
  ASSERT_EQ(mask.rows, 512);
  ASSERT_EQ(mask.cols, 512);
  Vec2 edge;
  ASSERT_TRUE(kb4.Project(Vec3(std::sin(M_PI / 3), 0.0, std::cos(M_PI / 3)), &edge));
  const double r = edge.x() - kb4.intrinsics().cx;
  EXPECT_NEAR(r, 200.0, 5.0);
  const double expected_share = M_PI * r * r / (512.0 * 512.0);
  EXPECT_NEAR(cv::countNonZero(mask) / (512.0 * 512.0), expected_share, 0.01);
  const int cx = static_cast<int>(kb4.intrinsics().cx), cy = static_cast<int>(kb4.intrinsics().cy);
  EXPECT_EQ(mask.at<uchar>(cy, cx), 255);
  EXPECT_EQ(mask.at<uchar>(cy, cx + static_cast<int>(r) - 3), 255);
  EXPECT_EQ(mask.at<uchar>(cy, cx + static_cast<int>(r) + 3), 0);
  EXPECT_EQ(mask.at<uchar>(0, 0), 0);
}

}  // namespace
}  // namespace dkvins::frontend
