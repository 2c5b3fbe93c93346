// KltTracker on synthetic images with known motion.
#include "frontend/klt_tracker.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "frontend/tracker.h"

namespace dkvins::frontend {
namespace {

constexpr int kW = 752, kH = 480;

CameraCalibration PinholeCalibration(const Vec3& p_B_C = Vec3::Zero()) {
  CameraIntrinsics k;
  k.width = kW;
  k.height = kH;
  k.fx = k.fy = 460.0;
  k.cx = 376.0;
  k.cy = 240.0;
  k.distortion = DistortionModel::kNone;
  k.coeffs.clear();
  CameraCalibration c;
  c.camera = Camera(k);
  c.T_B_C = SE3(Mat3::Identity(), p_B_C);
  return c;
}

// A plane covered with random Gaussian blobs (one per 8 px cell), rendered analytically so any
// warp is exact up to 8-bit quantisation (OpenCV's warp functions quantise the sub-pixel
// position to 1/32 px, which biases shifts by up to 0.05 px).
class BlobTexture {
 public:
  explicit BlobTexture(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> off(0.0, kCell), sig(2.5, 4.0), amp(-1.0, 1.0);
    for (int i = 0; i < kN * kN; ++i) blobs_.push_back({off(rng), off(rng), sig(rng), amp(rng)});
  }
  // Intensity at plane point (x, y), in [0, 255].
  double At(double x, double y) const {
    const int cx = static_cast<int>(std::floor(x / kCell)), cy = static_cast<int>(std::floor(y / kCell));
    double v = 0.0;
    for (int j = cy - 2; j <= cy + 2; ++j)
      for (int i = cx - 2; i <= cx + 2; ++i) {
        const Blob& b = blobs_[Index(i, j)];
        const double dx = x - (i * kCell + b.x), dy = y - (j * kCell + b.y);
        v += b.a * std::exp(-(dx * dx + dy * dy) / (2 * b.s * b.s));
      }
    return std::clamp(128.0 + 90.0 * v, 0.0, 255.0);
  }

 private:
  struct Blob {
    double x, y, s, a;
  };
  static constexpr int kN = 256;
  static constexpr double kCell = 8.0;
  static int Index(int i, int j) { return ((j % kN + kN) % kN) * kN + ((i % kN + kN) % kN); }
  std::vector<Blob> blobs_;
};

// Image of the texture seen through the homography H: the plane point q appears at pixel H q.
cv::Mat View(const BlobTexture& tex, const Mat3& H) {
  const Mat3 Hinv = H.inverse();
  cv::Mat img(kH, kW, CV_8UC1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const Vec3 q = Hinv * Vec3(u, v, 1.0);
      img.at<uchar>(v, u) = static_cast<uchar>(std::lround(tex.At(q.x() / q.z(), q.y() / q.z())));
    }
  return img;
}

Vec2 Apply(const Mat3& H, const Vec2& p) {
  const Vec3 q = H * Vec3(p.x(), p.y(), 1.0);
  return q.head<2>() / q.z();
}

FrontendOptions MonoOptions() {
  FrontendOptions o;
  o.stereo = false;
  o.equalize = false;  // CLAHE is not invariant to the warp; test LK itself
  return o;
}

std::map<FeatureId, TrackedFeature> ById(const FeatureFrame& f) {
  std::map<FeatureId, TrackedFeature> m;
  for (const auto& t : f.features) m[t.id] = t;
  return m;
}

// Tracks one frame through the motion H and returns the position errors of the tracked
// features whose 21x21 LK window lies inside the image (*interior) and of the others (*border).
void TrackThrough(const Mat3& H, std::vector<double>* interior, std::vector<double>* border) {
  const BlobTexture tex(11);
  KltTracker tracker(MonoOptions(), PinholeCalibration(), nullptr);
  const FeatureFrame f0 = tracker.Track(0, View(tex, Mat3::Identity()), cv::Mat());
  ASSERT_GE(f0.features.size(), 100u);
  EXPECT_EQ(f0.num_new, static_cast<int>(f0.features.size()));
  const FeatureFrame f1 = tracker.Track(50'000'000, View(tex, H), cv::Mat());
  const auto m0 = ById(f0);
  for (const auto& t : f1.features) {
    auto it = m0.find(t.id);
    if (it == m0.end()) {
      EXPECT_EQ(t.track_length, 1);
      continue;
    }
    EXPECT_EQ(t.track_length, 2);
    // Undistorted coordinates consistent with the pinhole intrinsics.
    EXPECT_NEAR(t.xy0.x(), (t.uv0.x() - 376.0) / 460.0, 1e-9);
    EXPECT_NEAR(t.xy0.y(), (t.uv0.y() - 240.0) / 460.0, 1e-9);
    const Vec2 p = it->second.uv0, q = Apply(H, p);
    const double margin = std::min({p.x(), p.y(), kW - 1 - p.x(), kH - 1 - p.y(), q.x(), q.y(), kW - 1 - q.x(),
                                    kH - 1 - q.y()});
    (margin > 11.0 ? interior : border)->push_back((t.uv0 - q).norm());
  }
  EXPECT_GE(interior->size() + border->size(), 0.9 * f0.features.size());
  EXPECT_GE(interior->size(), 100u);
  std::sort(interior->begin(), interior->end());
  std::sort(border->begin(), border->end());
}

double Quantile(const std::vector<double>& sorted, double q) {
  return sorted.empty() ? 0.0 : sorted[static_cast<size_t>(q * (sorted.size() - 1))];
}

TEST(KltTracker, SubpixelTranslationIsRecovered) {
  Mat3 H = Mat3::Identity();
  H(0, 2) = 3.3;
  H(1, 2) = -1.7;
  std::vector<double> interior, border;
  TrackThrough(H, &interior, &border);
  // Every feature with its window inside the image is within 0.1 px (typically ~0.01 px);
  // windows cut by the border are less accurate.
  EXPECT_LT(interior.back(), 0.1);
  EXPECT_LT(Quantile(interior, 0.5), 0.02);
  if (!border.empty()) {
    EXPECT_LT(border.back(), 0.5);
  }
}

TEST(KltTracker, HomographyIsRecovered) {
  // Small rotation about the optical axis, zoom and perspective, about the image centre.
  Mat3 C = Mat3::Identity();
  C(0, 2) = 376;
  C(1, 2) = 240;
  Mat3 A;
  const double a = 0.01, s = 1.01;  // ~0.6 deg roll and 1 % zoom between frames
  A << s * std::cos(a), -s * std::sin(a), 4.0, s * std::sin(a), s * std::cos(a), -2.5, 1e-5, -0.5e-5, 1.0;
  std::vector<double> interior, border;
  TrackThrough(C * A * C.inverse(), &interior, &border);
  // LK fits a translation to a slightly rotated/zoomed patch: small errors, a few up to ~0.2 px.
  EXPECT_LT(Quantile(interior, 0.5), 0.05);
  EXPECT_LT(Quantile(interior, 0.95), 0.1);
  EXPECT_LT(interior.back(), 0.3);
  if (!border.empty()) {
    EXPECT_LT(border.back(), 0.5);
  }
}

TEST(KltTracker, IdsAreStableAndTracksGrow) {
  const BlobTexture big(5);
  KltTracker tracker(MonoOptions(), PinholeCalibration(), nullptr);
  std::map<FeatureId, int> first_seen;
  FeatureFrame last;
  for (int k = 0; k < 6; ++k) {
    Mat3 H = Mat3::Identity();
    H(0, 2) = 1.5 * k;
    H(1, 2) = 0.7 * k;
    last = tracker.Track(k * 50'000'000LL, View(big, H), cv::Mat());
    std::set<FeatureId> ids;
    for (const auto& t : last.features) {
      EXPECT_TRUE(ids.insert(t.id).second) << "duplicate id " << t.id;
      if (!first_seen.count(t.id)) first_seen[t.id] = k;
      // track_length counts the frames since the id was first seen: no id gaps or reuse.
      EXPECT_EQ(t.track_length, k - first_seen[t.id] + 1) << "id " << t.id;
    }
  }
  int full = 0;
  for (const auto& t : last.features) full += t.track_length == 6;
  EXPECT_GE(full, 100);
}

TEST(KltTracker, PredictedRotationIsUsedAsInitialGuess) {
  // A large shift (~60 px) beyond what a 1-level pyramid can track, but with the predicted
  // rotation as initial guess LK converges.
  const BlobTexture big(9);
  FrontendOptions o = MonoOptions();
  o.pyramid_levels = 0;
  const double angle = 60.0 / 460.0;  // yaw: shifts the image by ~60 px
  const Mat3 R_Ck_Ckm1 = so3::Exp(Vec3(0, -angle, 0));
  // The homography of a pure rotation, K R K^-1.
  Mat3 K;
  K << 460, 0, 376, 0, 460, 240, 0, 0, 1;
  const Mat3 H = K * R_Ck_Ckm1 * K.inverse();
  auto run = [&](bool predict) {
    KltTracker tracker(o, PinholeCalibration(), nullptr);
    const FeatureFrame f0 = tracker.Track(0, View(big, Mat3::Identity()), cv::Mat());
    if (predict) tracker.SetPredictedRotation(R_Ck_Ckm1);
    const FeatureFrame f1 = tracker.Track(1, View(big, H), cv::Mat());
    const auto m0 = ById(f0);
    int good = 0;
    for (const auto& t : f1.features)
      if (m0.count(t.id) && (t.uv0 - Apply(H, m0.at(t.id).uv0)).norm() < 0.2) ++good;
    return good;
  };
  EXPECT_LT(run(false), 20);
  EXPECT_GE(run(true), 60);
}

// The camera translates sideways in front of two background planes (left half at 2 m: 10 px
// shift, right half at 4 m: 5 px; two planes so the fundamental matrix is unique) while a
// 200x150 "object" moves vertically, against the horizontal epipolar lines: F-matrix RANSAC
// removes the object's tracks and keeps the background.
TEST(KltTracker, RansacRejectsIndependentlyMovingObject) {
  const BlobTexture bg(21), obj(22);
  const cv::Rect box(120, 180, 200, 150);
  const cv::Rect right_half(kW / 2, 0, kW - kW / 2, kH);
  auto shifted = [](const BlobTexture& tex, double dx, double dy) {
    Mat3 H = Mat3::Identity();
    H(0, 2) = dx;
    H(1, 2) = dy;
    return View(tex, H);
  };
  cv::Mat img0 = shifted(bg, 0, 0);
  shifted(obj, 0, 0)(box).copyTo(img0(box));
  cv::Mat img1 = shifted(bg, 10, 0);
  shifted(bg, 5, 0)(right_half).copyTo(img1(right_half));
  shifted(obj, 0, 5)(box).copyTo(img1(box));
  const cv::Rect inner(box.x + 15, box.y + 15, box.width - 30, box.height - 30);
  for (bool ransac : {true, false}) {
    FrontendOptions o = MonoOptions();
    o.use_ransac = ransac;
    KltTracker tracker(o, PinholeCalibration(), nullptr);
    const FeatureFrame f0 = tracker.Track(0, img0, cv::Mat());
    const FeatureFrame f1 = tracker.Track(1, img1, cv::Mat());
    const auto m0 = ById(f0);
    int obj_tracked = 0, bg_tracked = 0, obj_before = 0;
    for (const auto& t : f0.features) obj_before += inner.contains(cv::Point(t.uv0.x(), t.uv0.y()));
    for (const auto& t : f1.features) {
      if (!m0.count(t.id)) continue;
      const Vec2 p = m0.at(t.id).uv0;
      (inner.contains(cv::Point(p.x(), p.y())) ? obj_tracked : bg_tracked)++;
    }
    ASSERT_GE(obj_before, 8);
    if (ransac) {
      EXPECT_EQ(obj_tracked, 0);
      EXPECT_GE(f1.num_rejected_ransac, obj_before);
      EXPECT_GE(bg_tracked, 80);
    } else {
      EXPECT_GE(obj_tracked, obj_before - 2);
      EXPECT_EQ(f1.num_rejected_ransac, 0);
    }
  }
}

TEST(KltTracker, BlackFrameGivesNoFeaturesThenRedetects) {
  const BlobTexture big(2);
  KltTracker tracker(MonoOptions(), PinholeCalibration(), nullptr);
  EXPECT_GE(tracker.Track(0, View(big, Mat3::Identity()), cv::Mat()).features.size(), 100u);
  const cv::Mat black(kH, kW, CV_8UC1, cv::Scalar(0));
  const FeatureFrame fb = tracker.Track(1, black, cv::Mat());
  EXPECT_EQ(fb.features.size(), 0u);
  EXPECT_EQ(fb.num_new, 0);
  EXPECT_EQ(tracker.Track(2, black, cv::Mat()).features.size(), 0u);
  const FeatureFrame fa = tracker.Track(3, View(big, Mat3::Identity()), cv::Mat());
  EXPECT_GE(fa.features.size(), 100u);
  EXPECT_EQ(fa.num_new, static_cast<int>(fa.features.size()));
  for (const auto& t : fa.features) EXPECT_EQ(t.track_length, 1);
}

TEST(KltTracker, FeaturesRespectMinDistanceAndMaxCount) {
  const BlobTexture big(4);
  for (double min_d : {30.0, 12.5}) {
    FrontendOptions o = MonoOptions();
    o.min_distance = min_d;
    o.max_features = 400;
    KltTracker tracker(o, PinholeCalibration(), nullptr);
    for (int k = 0; k < 5; ++k) {
      Mat3 H = Mat3::Identity();
      H(0, 2) = -2.0 * k;  // features converge/diverge relative to new detections
      H(0, 0) = 1.0 + 0.01 * k;
      const FeatureFrame f = tracker.Track(k, View(big, H), cv::Mat());
      ASSERT_LE(f.features.size(), 400u);
      EXPECT_GE(f.features.size(), 100u);
      for (size_t i = 0; i < f.features.size(); ++i)
        for (size_t j = i + 1; j < f.features.size(); ++j)
          ASSERT_GE((f.features[i].uv0 - f.features[j].uv0).norm(), min_d)
              << "frame " << k << " ids " << f.features[i].id << ", " << f.features[j].id;
    }
  }
  // max_features caps the count.
  FrontendOptions o = MonoOptions();
  o.max_features = 20;
  KltTracker tracker(o, PinholeCalibration(), nullptr);
  EXPECT_EQ(tracker.Track(0, View(big, Mat3::Identity()), cv::Mat()).features.size(), 20u);
}

// detect_min_missing: a frame with fewer missing features than that gets no new ones; one with
// more is refilled. Shifts that push some tracks out of the image give both kinds of frames.
TEST(KltTracker, DetectsOnlyWhenEnoughFeaturesAreMissing) {
  const BlobTexture big(6);
  int few_missing = 0, many_missing = 0;
  for (int shift = 4; shift <= 120; shift += 4) {
    FrontendOptions o = MonoOptions();
    o.max_features = 60;
    o.detect_min_missing = 10;
    KltTracker tracker(o, PinholeCalibration(), nullptr);
    ASSERT_EQ(tracker.Track(0, View(big, Mat3::Identity()), cv::Mat()).features.size(), 60u);
    Mat3 H = Mat3::Identity();
    H(0, 2) = -shift;
    const FeatureFrame f = tracker.Track(1, View(big, H), cv::Mat());
    const int missing = 60 - (static_cast<int>(f.features.size()) - f.num_new);
    if (missing > 0 && missing < 10) {
      ++few_missing;
      EXPECT_EQ(f.num_new, 0) << "shift " << shift << ": " << missing << " missing";
    } else if (missing >= 10) {
      ++many_missing;
      EXPECT_GT(f.num_new, 0) << "shift " << shift << ": " << missing << " missing";
    }
  }
  EXPECT_GT(few_missing, 0) << "no shift lost between 1 and 9 tracks: the test saw no frame to skip";
  EXPECT_GT(many_missing, 0);
}

TEST(KltTracker, StereoOnRectifiedPairMatchesKnownDisparity) {
  // cam1 0.1 m to the right of cam0, same orientation: a fronto-parallel plane at depth Z
  // shows a disparity of f b / Z = 460 * 0.1 / 2 = 23 px.
  const BlobTexture big(8);
  const CameraCalibration cam0 = PinholeCalibration(), cam1 = PinholeCalibration(Vec3(0.1, 0, 0));
  FrontendOptions o;
  o.equalize = false;
  auto tracker = MakeTracker(o, cam0, &cam1);
  EXPECT_EQ(tracker->name(), "klt");
  Mat3 H = Mat3::Identity();
  H(0, 2) = -23.0;
  const FeatureFrame f = tracker->Track(0, View(big, Mat3::Identity()), View(big, H));
  int matched = 0;
  for (const auto& t : f.features) {
    if (!t.has_right) continue;
    ++matched;
    EXPECT_NEAR(t.uv1.x(), t.uv0.x() - 23.0, 0.1);
    EXPECT_NEAR(t.uv1.y(), t.uv0.y(), 0.1);
  }
  EXPECT_GE(matched, static_cast<int>(0.8 * f.features.size()));
  EXPECT_EQ(f.num_rejected_epipolar, 0);

  // A vertical offset of 3 px violates the epipolar constraint of this rig: all rejected.
  auto tracker2 = MakeTracker(o, cam0, &cam1);
  H(1, 2) = 3.0;
  const FeatureFrame g = tracker2->Track(0, View(big, Mat3::Identity()), View(big, H));
  int matched2 = 0;
  for (const auto& t : g.features) matched2 += t.has_right;
  EXPECT_EQ(matched2, 0);
  EXPECT_GE(g.num_rejected_epipolar, static_cast<int>(0.8 * g.features.size()));
}

TEST(KltTracker, MonoWhenRightImageEmptyOrNoCam1) {
  const BlobTexture big(6);
  const CameraCalibration cam0 = PinholeCalibration(), cam1 = PinholeCalibration(Vec3(0.1, 0, 0));
  auto stereo = MakeTracker(FrontendOptions(), cam0, &cam1);
  for (const auto& t : stereo->Track(0, View(big, Mat3::Identity()), cv::Mat()).features) EXPECT_FALSE(t.has_right);
  auto mono = MakeTracker(FrontendOptions(), cam0, nullptr);
  const cv::Mat img = View(big, Mat3::Identity());
  for (const auto& t : mono->Track(0, img, img).features) EXPECT_FALSE(t.has_right);
}

TEST(KltTracker, BadImagesThrowDataError) {
  KltTracker tracker(MonoOptions(), PinholeCalibration(), nullptr);
  EXPECT_THROW(tracker.Track(0, cv::Mat(), cv::Mat()), DataError);
  try {
    tracker.Track(7, cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), cv::Mat());
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("752x480"), std::string::npos) << e.what();
  }
  EXPECT_THROW(tracker.Track(0, cv::Mat(kH, kW, CV_32FC1, cv::Scalar(0)), cv::Mat()), DataError);
  // A wrong-sized right image is an error too (when stereo is on).
  const CameraCalibration cam1 = PinholeCalibration(Vec3(0.1, 0, 0));
  auto stereo = MakeTracker(FrontendOptions(), PinholeCalibration(), &cam1);
  EXPECT_THROW(stereo->Track(0, cv::Mat(kH, kW, CV_8UC1, cv::Scalar(0)), cv::Mat(10, 10, CV_8UC1)), DataError);
  // Colour input is accepted (converted to gray).
  cv::Mat bgr;
  cv::cvtColor(View(BlobTexture(1), Mat3::Identity()), bgr, cv::COLOR_GRAY2BGR);
  EXPECT_GE(tracker.Track(1, bgr, cv::Mat()).features.size(), 100u);
}

TEST(KltTracker, FactoryRejectsBadOptions) {
  FrontendOptions o;
  o.tracker = "nope";
  EXPECT_THROW(MakeTracker(o, PinholeCalibration(), nullptr), ConfigError);
  o = FrontendOptions();
  o.klt_window = 4;
  EXPECT_THROW(MakeTracker(o, PinholeCalibration(), nullptr), ConfigError);
}

// Right image of the blob plane at disparity d px (cam1 to the right: points move left).
cv::Mat RightAtDisparity(const BlobTexture& tex, double d) {
  Mat3 S = Mat3::Identity();
  S(0, 2) = -d;
  return View(tex, S);
}

// Counts the right matches of f and the largest error against disparity d.
std::pair<int, double> StereoMatchesAt(const FeatureFrame& f, double d) {
  int matched = 0;
  double worst = 0.0;
  for (const auto& t : f.features) {
    if (!t.has_right) continue;
    ++matched;
    worst = std::max(worst, (t.uv1 - (t.uv0 - Vec2(d, 0.0))).norm());
  }
  return {matched, worst};
}

TEST(KltTracker, StereoSeededByThePreviousDisparityFollowsItBeyondTheSearchsReach) {
  // No pyramid: LK from the infinite-depth guess reaches ~10 px, so a disparity that grows by
  // 4 px a frame to 29 px is found only when each frame starts at the previous one.
  const BlobTexture big(8);
  const CameraCalibration cam0 = PinholeCalibration(), cam1 = PinholeCalibration(Vec3(0.1, 0, 0));
  FrontendOptions o;
  o.equalize = false;
  o.pyramid_levels = 0;
  o.stereo_back_check = false;
  const cv::Mat left = View(big, Mat3::Identity());
  for (const int seeded_levels : {0, -1}) {
    o.stereo_seeded_levels = seeded_levels;
    KltTracker tracker(o, cam0, &cam1);
    FeatureFrame f;
    for (int k = 0; k <= 6; ++k) f = tracker.Track(k * 50'000'000LL, left, RightAtDisparity(big, 5.0 + 4.0 * k));
    const auto [matched, worst] = StereoMatchesAt(f, 29.0);
    if (seeded_levels == 0) {
      EXPECT_GE(matched, static_cast<int>(0.8 * f.features.size()));
      EXPECT_LT(worst, 0.1);
    } else {
      EXPECT_LT(matched, static_cast<int>(0.2 * f.features.size()));
    }
  }
}

}  // namespace
}  // namespace dkvins::frontend

namespace dkvins::frontend {
namespace {

// Without the backward LK passes (temporal_back_check / stereo_back_check off) tracks and stereo
// matches are still right on clean motion, and the epipolar check still rejects a wrong rig.
TEST(KltTracker, BackChecksOffStillTrackAndMatch) {
  const BlobTexture big(8);
  const CameraCalibration cam0 = PinholeCalibration(), cam1 = PinholeCalibration(Vec3(0.1, 0, 0));
  FrontendOptions o;
  o.equalize = false;
  o.temporal_back_check = false;
  o.stereo_back_check = false;
  KltTracker tracker(o, cam0, &cam1);
  Mat3 S = Mat3::Identity();
  S(0, 2) = -23.0;  // stereo disparity of the plane
  Mat3 M = Mat3::Identity();
  M(0, 2) = 3.3;
  M(1, 2) = -1.7;
  const FeatureFrame f0 = tracker.Track(0, View(big, Mat3::Identity()), View(big, S));
  const FeatureFrame f1 = tracker.Track(50'000'000, View(big, M), View(big, S * M));
  const auto m0 = ById(f0);
  // Without the backward pass a few features whose window the border cuts are less accurate
  // (the back check is what drops them): bound the bulk tightly and the worst loosely.
  std::vector<double> temporal_err, stereo_err;
  for (const auto& t : f1.features) {
    if (t.has_right) stereo_err.push_back((t.uv1 - (t.uv0 - Vec2(23.0, 0.0))).norm());
    if (m0.count(t.id)) temporal_err.push_back((t.uv0 - Apply(M, m0.at(t.id).uv0)).norm());
  }
  ASSERT_GE(temporal_err.size(), 0.9 * f0.features.size());
  ASSERT_GE(stereo_err.size(), 0.8 * f1.features.size());
  std::sort(temporal_err.begin(), temporal_err.end());
  std::sort(stereo_err.begin(), stereo_err.end());
  EXPECT_LT(Quantile(temporal_err, 0.5), 0.02);
  EXPECT_LT(Quantile(temporal_err, 0.9), 0.1);
  EXPECT_LT(temporal_err.back(), 1.0);
  EXPECT_LT(Quantile(stereo_err, 0.5), 0.05);
  EXPECT_LT(Quantile(stereo_err, 0.9), 0.1);
  EXPECT_LT(stereo_err.back(), 1.0);

  Mat3 bad = S;
  bad(1, 2) = 3.0;  // vertical offset: off the epipolar lines of this rig
  KltTracker tracker2(o, cam0, &cam1);
  const FeatureFrame g = tracker2.Track(0, View(big, Mat3::Identity()), View(big, bad));
  for (const auto& t : g.features) EXPECT_FALSE(t.has_right);
}

}  // namespace
}  // namespace dkvins::frontend
