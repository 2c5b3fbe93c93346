// MatchingTracker (with the ORB extractor and the brute-force matcher) on synthetic images with
// known motion: a random texture translated by a known number of pixels per frame.
#include "frontend/matching_tracker.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "frontend/bf_matcher.h"
#include "frontend/opencv_extractors.h"

namespace dkvins::frontend {
namespace {

constexpr int kW = 640, kH = 480;
constexpr double kF = 460.0;

CameraCalibration Pinhole(const Vec3& p_B_C = Vec3::Zero()) {
  CameraIntrinsics k;
  k.width = kW;
  k.height = kH;
  k.fx = k.fy = kF;
  k.cx = 320.0;
  k.cy = 240.0;
  k.distortion = DistortionModel::kNone;
  k.coeffs.clear();
  CameraCalibration c;
  c.camera = Camera(k);
  c.T_B_C = SE3(Mat3::Identity(), p_B_C);
  return c;
}

// A large smoothed random texture; frames are kW x kH crops of it.
const cv::Mat& World() {
  static const cv::Mat world = [] {
    cv::Mat noise(1400 / 4, 1600 / 4, CV_8U);
    cv::RNG rng(11);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::Mat big;
    cv::resize(noise, big, cv::Size(1600, 1400), 0, 0, cv::INTER_CUBIC);
    cv::GaussianBlur(big, big, cv::Size(0, 0), 1.0);
    return big;
  }();
  return world;
}

// Image whose content is the world shifted by (dx, dy) px (integer: exact).
cv::Mat Frame(int dx, int dy) { return World()(cv::Rect(400 - dx, 400 - dy, kW, kH)).clone(); }

FrontendOptions OrbOptions() {
  FrontendOptions o;
  o.tracker = "orb";
  o.max_features = 150;
  o.min_distance = 20.0;
  o.ransac_threshold_px = 2.0;
  return o;
}

std::unique_ptr<MatchingTracker> MakeOrb(const FrontendOptions& o, const CameraCalibration& c0,
                                         const CameraCalibration* c1,
                                         std::unique_ptr<DescriptorMatcher> temporal = nullptr) {
  if (!temporal) temporal = std::make_unique<BruteForceMatcher>(o.descriptor.ratio, false);
  return std::make_unique<MatchingTracker>(o, c0, c1, std::make_unique<OpenCvExtractor>("orb", o.descriptor),
                                           std::move(temporal), std::make_unique<BruteForceMatcher>(o.descriptor.ratio, false));
}

struct Motion {
  int continued = 0;
  int off = 0;  // continued tracks whose displacement is > 4 px from the true one (a keypoint of ORB level
                // 7 is quantised to 1.2^7 = 3.6 px)
  std::vector<double> err;
};

Motion CompareFrames(const FeatureFrame& a, const FeatureFrame& b, const Vec2& shift) {
  std::map<FeatureId, Vec2> prev;
  for (const auto& f : a.features) prev[f.id] = f.uv0;
  Motion m;
  for (const auto& f : b.features) {
    auto it = prev.find(f.id);
    if (it == prev.end()) {
      EXPECT_EQ(f.track_length, 1);
      continue;
    }
    ++m.continued;
    const double e = (f.uv0 - it->second - shift).norm();
    m.err.push_back(e);
    m.off += e > 4.0;
  }
  return m;
}

TEST(MatchingTracker, IdsFollowAKnownTranslation) {
  const CameraCalibration cam = Pinhole();
  const FrontendOptions o = OrbOptions();
  auto tracker = MakeOrb(o, cam, nullptr);
  EXPECT_EQ(tracker->name(), "orb");
  const int dx = 6, dy = -4;
  std::vector<FeatureFrame> frames;
  for (int k = 0; k < 6; ++k) frames.push_back(tracker->Track(1000 * k, Frame(k * dx, k * dy), cv::Mat()));
  EXPECT_EQ(frames[0].num_new, static_cast<int>(frames[0].features.size()));
  EXPECT_GE(frames[0].features.size(), 140u);
  std::map<FeatureId, int> first_seen;
  for (size_t k = 0; k < frames.size(); ++k) {
    const FeatureFrame& f = frames[k];
    EXPECT_EQ(f.t, static_cast<Timestamp>(1000 * k));
    ASSERT_LE(static_cast<int>(f.features.size()), o.max_features);
    std::set<FeatureId> ids;
    int fresh = 0;
    for (size_t i = 0; i < f.features.size(); ++i) {
      const auto& a = f.features[i];
      EXPECT_TRUE(ids.insert(a.id).second);
      EXPECT_FALSE(a.has_right);
      EXPECT_NEAR(a.xy0.x(), (a.uv0.x() - 320.0) / kF, 1e-9);
      if (!first_seen.count(a.id)) first_seen[a.id] = static_cast<int>(k);
      EXPECT_EQ(a.track_length, static_cast<int>(k) - first_seen[a.id] + 1) << "id " << a.id;
      fresh += a.track_length == 1;
      for (size_t j = i + 1; j < f.features.size(); ++j) ASSERT_GE((a.uv0 - f.features[j].uv0).norm(), o.min_distance);
    }
    EXPECT_EQ(fresh, f.num_new);
    if (k == 0) continue;
    const Motion m = CompareFrames(frames[k - 1], f, Vec2(dx, dy));
    // Most tracks continue (measured 54-58%: ~92% of the tracked keypoints are re-detected
    // within 2 px, but on this self-similar texture the ratio test drops a third of them),
    // nearly all with the true displacement (keypoints on coarse pyramid levels are
    // quantised to the level's pixel size).
    EXPECT_GE(m.continued, 0.45 * frames[k - 1].features.size()) << "frame " << k;
    EXPECT_LE(m.off, 0.02 * m.continued) << "frame " << k;
    std::vector<double> e = m.err;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    EXPECT_LT(e[e.size() / 2], 1.2) << "frame " << k;  // measured 0.98
  }
  // Tracks persist: some ids were seen in all six frames.
  int full = 0;
  for (const auto& a : frames.back().features) full += a.track_length == 6;
  EXPECT_GE(full, 10);  // measured 17
  // Reset: no continued track, ids keep increasing.
  FeatureId max_id = 0;
  for (const auto& a : frames.back().features) max_id = std::max(max_id, a.id);
  tracker->Reset();
  const FeatureFrame r = tracker->Track(9000, Frame(0, 0), cv::Mat());
  ASSERT_FALSE(r.features.empty());
  for (const auto& a : r.features) {
    EXPECT_EQ(a.track_length, 1);
    EXPECT_GT(a.id, max_id);
  }
  EXPECT_EQ(tracker->last_left().type, DescriptorType::kBinary);
  EXPECT_GE(tracker->last_left().size(), static_cast<int>(r.features.size()));
}

// Wraps a matcher and swaps the train indices of pairs of its matches (each index still used
// once): gross outliers that only geometry can find.
class CorruptingMatcher : public DescriptorMatcher {
 public:
  explicit CorruptingMatcher(bool geometric) : inner_(0.7, false), geometric_(geometric) {}
  std::string name() const override { return "corrupting"; }
  bool geometric_quality() const override { return geometric_; }
  std::vector<cv::DMatch> Match(const ExtractedFeatures& a, const ExtractedFeatures& b, const cv::Mat& allowed) override {
    std::vector<cv::DMatch> m = inner_.Match(a, b, allowed);
    const size_t half = m.size() / 2;
    corrupted = 0;
    for (size_t k = 0; k + half < m.size(); k += 10) {
      std::swap(m[k].trainIdx, m[k + half].trainIdx);
      corrupted += 2;
    }
    return m;
  }
  int corrupted = 0;

 private:
  BruteForceMatcher inner_;
  bool geometric_;
};

struct OutlierRun {
  int rejected = 0, corrupted = 0, off = 0, continued = 0;
};

OutlierRun RunWithOutliers(bool use_ransac, bool geometric, bool skip) {
  FrontendOptions o = OrbOptions();
  o.match_radius_px = 0.0;  // no gate: the corrupted pairs reach RANSAC
  o.use_ransac = use_ransac;
  o.skip_ransac_for_learned_matcher = skip;
  auto matcher = std::make_unique<CorruptingMatcher>(geometric);
  CorruptingMatcher* raw = matcher.get();
  auto tracker = MakeOrb(o, Pinhole(), nullptr, std::move(matcher));
  OutlierRun run;
  FeatureFrame prev = tracker->Track(0, Frame(0, 0), cv::Mat());
  for (int k = 1; k < 4; ++k) {
    const FeatureFrame f = tracker->Track(1000 * k, Frame(5 * k, 3 * k), cv::Mat());
    run.rejected += f.num_rejected_ransac;
    run.corrupted += raw->corrupted;
    const Motion m = CompareFrames(prev, f, Vec2(5, 3));
    run.off += m.off;
    run.continued += m.continued;
    prev = f;
  }
  return run;
}

TEST(MatchingTracker, RansacRemovesInjectedOutliers) {
  const OutlierRun with = RunWithOutliers(true, false, false);
  std::cout << "injected " << with.corrupted << ", RANSAC rejected " << with.rejected << ", wrong tracks " << with.off
            << " of " << with.continued << "\n";
  ASSERT_GE(with.corrupted, 100);
  EXPECT_GE(with.rejected, with.corrupted);  // all injected ones (and a few true ones)
  EXPECT_LT(with.rejected, with.corrupted + 0.1 * with.continued);
  EXPECT_LE(with.off, 2);  // measured 1 (a coarse-level keypoint)
  EXPECT_GE(with.continued, 150);  // measured 203
  // Without RANSAC the swapped pairs become wrong tracks.
  const OutlierRun without = RunWithOutliers(false, false, false);
  EXPECT_EQ(without.rejected, 0);
  EXPECT_GE(without.off, 20);
  // A matcher with geometric_quality() and skip_ransac_for_learned_matcher: RANSAC only counts.
  const OutlierRun skipped = RunWithOutliers(true, true, true);
  EXPECT_GE(skipped.rejected, skipped.corrupted);
  EXPECT_GE(skipped.off, 20);
  // ... but the option alone (matcher without geometric quality) does not skip.
  EXPECT_LE(RunWithOutliers(true, false, true).off, 2);
}

TEST(MatchingTracker, RotationHintGatesCandidates) {
  FrontendOptions o = OrbOptions();
  o.match_radius_px = 25.0;
  const int shift = 30;  // px per frame, more than the gate
  // A rotation about the camera y axis moving the centre of the image by `shift` px.
  const double phi = std::atan(shift / kF);
  const Mat3 R = (Eigen::AngleAxisd(phi, Vec3::UnitY())).toRotationMatrix();
  int continued[2] = {0, 0}, off[2] = {0, 0}, total = 0;
  for (int hint = 0; hint < 2; ++hint) {
    auto tracker = MakeOrb(o, Pinhole(), nullptr);
    FeatureFrame prev = tracker->Track(0, Frame(0, 0), cv::Mat());
    for (int k = 1; k < 3; ++k) {
      if (hint) tracker->SetPredictedRotation(R);
      const FeatureFrame f = tracker->Track(1000 * k, Frame(shift * k, 0), cv::Mat());
      const Motion m = CompareFrames(prev, f, Vec2(shift, 0));
      continued[hint] += m.continued;
      off[hint] += m.off;
      if (hint) total += static_cast<int>(prev.features.size());
      prev = f;
    }
  }
  EXPECT_LT(continued[0], 0.1 * total);
  EXPECT_GE(continued[1], 0.6 * total);
  EXPECT_EQ(off[1], 0);
}

TEST(MatchingTracker, StereoOnAFrontoParallelPlane) {
  // cam1 0.1 m to the right of cam0, plane at 2.3 m: disparity f b / Z = 20 px exactly.
  const CameraCalibration cam0 = Pinhole(), cam1 = Pinhole(Vec3(0.1, 0.0, 0.0));
  const FrontendOptions o = OrbOptions();
  auto tracker = MakeOrb(o, cam0, &cam1);
  int stereo = 0, total = 0, wrong = 0;
  for (int k = 0; k < 3; ++k) {
    const FeatureFrame f = tracker->Track(1000 * k, Frame(4 * k, 0), Frame(4 * k - 20, 0));
    for (const auto& a : f.features) {
      ++total;
      if (!a.has_right) continue;
      ++stereo;
      EXPECT_NEAR(a.uv1.y(), a.uv0.y(), 1.0);  // epipolar line: the same row
      wrong += (a.uv1 - (a.uv0 - Vec2(20.0, 0.0))).norm() > 4.0;
      EXPECT_NEAR(a.xy1.x(), (a.uv1.x() - 320.0) / kF, 1e-9);
    }
  }
  std::cout << "stereo " << stereo << " of " << total << ", wrong disparity " << wrong << "\n";
  EXPECT_GE(stereo, 0.6 * total);
  // Matches along the row to a similar-looking patch survive the ratio test (measured 11 of 307).
  EXPECT_LE(wrong, 0.06 * stereo);
  // Mono when no right image is given.
  const FeatureFrame mono = tracker->Track(5000, Frame(0, 0), cv::Mat());
  for (const auto& a : mono.features) EXPECT_FALSE(a.has_right);
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 1e9;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// refine_lk: ORB keypoints (quantised to their pyramid level) moved by Lucas-Kanade to the
// exact displacement, temporally (6, -4) px per frame and in stereo (20 px disparity).
TEST(MatchingTracker, LkRefinementRecoversExactDisplacements) {
  const CameraCalibration cam0 = Pinhole(), cam1 = Pinhole(Vec3(0.1, 0.0, 0.0));
  const int dx = 6, dy = -4;
  double temporal_median[2], stereo_median[2];
  int continued[2] = {0, 0}, stereo[2] = {0, 0};
  for (int refine = 0; refine < 2; ++refine) {
    FrontendOptions o = OrbOptions();
    o.refine_lk = refine == 1;
    auto tracker = MakeOrb(o, cam0, &cam1);
    std::vector<double> te, se;
    FeatureFrame prev;
    for (int k = 0; k < 5; ++k) {
      const FeatureFrame f = tracker->Track(1000 * k, Frame(k * dx, k * dy), Frame(k * dx - 20, k * dy));
      if (k > 0) {
        const Motion m = CompareFrames(prev, f, Vec2(dx, dy));
        te.insert(te.end(), m.err.begin(), m.err.end());
        continued[refine] += m.continued;
      }
      for (const auto& a : f.features) {
        if (!a.has_right) continue;
        ++stereo[refine];
        se.push_back((a.uv1 - (a.uv0 - Vec2(20.0, 0.0))).norm());
        EXPECT_NEAR(a.xy1.x(), (a.uv1.x() - 320.0) / kF, 1e-9);
      }
      for (const auto& a : f.features) EXPECT_NEAR(a.xy0.y(), (a.uv0.y() - 240.0) / kF, 1e-9);
      prev = f;
    }
    temporal_median[refine] = MedianOf(te);
    stereo_median[refine] = MedianOf(se);
  }
  std::cout << "median error, detected -> refined: temporal " << temporal_median[0] << " -> " << temporal_median[1]
            << " px, stereo " << stereo_median[0] << " -> " << stereo_median[1] << " px\n";
  EXPECT_GT(temporal_median[0], 0.3);  // the detections alone are not sub-pixel accurate
  EXPECT_LT(temporal_median[1], 0.05);
  EXPECT_LT(stereo_median[1], 0.05);
  // Refinement changes positions, hardly which features are tracked or matched (positions feed
  // the next frame's gate and RANSAC; a refinement that leaves the epipolar band drops a match).
  EXPECT_GE(continued[1], 0.95 * continued[0]);
  EXPECT_GE(stereo[1], 0.95 * stereo[0]);
}

TEST(MatchingTracker, TwoRunsGiveIdenticalFrames) {
  const CameraCalibration cam0 = Pinhole(), cam1 = Pinhole(Vec3(0.1, 0.0, 0.0));
  std::vector<FeatureFrame> runs[2];
  for (auto& run : runs) {
    auto tracker = MakeOrb(OrbOptions(), cam0, &cam1);
    for (int k = 0; k < 3; ++k) run.push_back(tracker->Track(k, Frame(5 * k, 2 * k), Frame(5 * k - 20, 2 * k)));
  }
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(runs[0][k].features.size(), runs[1][k].features.size());
    EXPECT_EQ(runs[0][k].num_new, runs[1][k].num_new);
    EXPECT_EQ(runs[0][k].num_rejected_ransac, runs[1][k].num_rejected_ransac);
    for (size_t i = 0; i < runs[0][k].features.size(); ++i) {
      const auto &a = runs[0][k].features[i], &b = runs[1][k].features[i];
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.uv0, b.uv0);
      EXPECT_EQ(a.has_right, b.has_right);
      EXPECT_EQ(a.uv1, b.uv1);
      EXPECT_EQ(a.track_length, b.track_length);
    }
  }
}

TEST(MatchingTracker, BadImagesAndOptions) {
  const CameraCalibration cam = Pinhole();
  auto tracker = MakeOrb(OrbOptions(), cam, nullptr);
  EXPECT_THROW(tracker->Track(0, cv::Mat(), cv::Mat()), DataError);
  EXPECT_THROW(tracker->Track(0, cv::Mat(100, 100, CV_8U, cv::Scalar(0)), cv::Mat()), DataError);
  EXPECT_THROW(tracker->Track(0, cv::Mat(kH, kW, CV_16U, cv::Scalar(0)), cv::Mat()), DataError);
  EXPECT_THROW(tracker->Track(0, cv::Mat(kH, kW, CV_8UC2, cv::Scalar(0)), cv::Mat()), DataError);
  // A blank image is not an error: no features.
  EXPECT_TRUE(tracker->Track(0, cv::Mat(kH, kW, CV_8U, cv::Scalar(90)), cv::Mat()).features.empty());
  // BGR input is converted.
  cv::Mat bgr;
  cv::cvtColor(Frame(0, 0), bgr, cv::COLOR_GRAY2BGR);
  EXPECT_FALSE(tracker->Track(1, bgr, cv::Mat()).features.empty());
  FrontendOptions bad = OrbOptions();
  bad.max_features = 0;
  EXPECT_THROW(MakeOrb(bad, cam, nullptr), ConfigError);
  EXPECT_THROW(MatchingTracker(OrbOptions(), cam, nullptr, nullptr, nullptr, nullptr), ConfigError);
}

// describe_interval 3: frames 1, 2, 4, 5 follow the tracks by LK (exact on integer shifts), keep
// their ids, start no track and extract nothing; frames 0, 3, 6 are descriptor frames.
TEST(MatchingTracker, DescribeIntervalFollowsTracksByLkBetweenDescriptorFrames) {
  const CameraCalibration cam0 = Pinhole(), cam1 = Pinhole(Vec3(0.1, 0.0, 0.0));
  FrontendOptions o = OrbOptions();
  o.describe_interval = 3;
  auto tracker = MakeOrb(o, cam0, &cam1);
  const int dx = 5, dy = -3;
  FeatureFrame prev;
  int followed = 0, stereo = 0, described_new = 0;
  for (int k = 0; k < 7; ++k) {
    const FeatureFrame f = tracker->Track(1000 * k, Frame(k * dx, k * dy), Frame(k * dx - 20, k * dy));
    const bool described = k % 3 == 0;
    EXPECT_EQ(tracker->LastLeftFeatures() != nullptr, described) << "frame " << k;
    if (k > 0 && described) described_new += f.num_new;
    if (k > 0 && !described) {
      EXPECT_EQ(f.num_new, 0) << "frame " << k;
      const Motion m = CompareFrames(prev, f, Vec2(dx, dy));
      EXPECT_EQ(m.continued, static_cast<int>(f.features.size())) << "frame " << k;  // only continued tracks
      EXPECT_GE(m.continued, 0.9 * prev.features.size()) << "frame " << k;
      EXPECT_LT(MedianOf(m.err), 0.05) << "frame " << k;
      EXPECT_EQ(m.off, 0) << "frame " << k;
      followed += m.continued;
      for (const auto& a : f.features) {
        EXPECT_NEAR(a.xy0.x(), (a.uv0.x() - 320.0) / kF, 1e-9);
        if (!a.has_right) continue;
        ++stereo;
        EXPECT_LT((a.uv1 - (a.uv0 - Vec2(20.0, 0.0))).norm(), 0.1);
        EXPECT_NEAR(a.xy1.x(), (a.uv1.x() - 320.0) / kF, 1e-9);
      }
    }
    prev = f;
  }
  EXPECT_GE(stereo, 0.8 * followed);
  EXPECT_GT(described_new, 0);  // descriptor frames refill the budget
  // Tracks started on frame 0 survive the descriptor frames 3 and 6 (descriptor re-matching).
  int full = 0;
  for (const auto& a : prev.features) full += a.track_length == 7;
  EXPECT_GE(full, 10);
  // A reset starts over with a descriptor frame.
  tracker->Reset();
  tracker->Track(9000, Frame(0, 0), Frame(-20, 0));
  EXPECT_NE(tracker->LastLeftFeatures(), nullptr);
}

// describe_below_tracked: when fewer than that fraction of the last descriptor frame's tracks
// are left, the next frame is a descriptor frame; with fewer detections (half the image blank)
// the threshold follows what the detector gave.
TEST(MatchingTracker, ThinTracksForceADescriptorFrame) {
  FrontendOptions o = OrbOptions();
  o.describe_interval = 100;
  o.describe_below_tracked = 0.8;
  for (int half_blank = 0; half_blank < 2; ++half_blank) {
    auto tracker = MakeOrb(o, Pinhole(), nullptr);
    auto image = [&](int k) {
      cv::Mat img = Frame(4 * k, 0);
      if (half_blank) img(cv::Rect(0, 0, kW / 2, kH)).setTo(128);
      return img;
    };
    const FeatureFrame first = tracker->Track(0, image(0), cv::Mat());
    // The same image again: LK keeps every track, no descriptor frame for 100 frames.
    const FeatureFrame same = tracker->Track(1000, image(0), cv::Mat());
    EXPECT_EQ(same.features.size(), first.features.size());
    EXPECT_EQ(tracker->LastLeftFeatures(), nullptr) << "half blank " << half_blank;
    // A jump of 300 px: most tracks leave the image, LK keeps few, the next frame describes.
    const FeatureFrame jumped = tracker->Track(2000, Frame(300, 0), cv::Mat());
    ASSERT_LT(jumped.features.size(), 0.8 * same.features.size());
    EXPECT_EQ(tracker->LastLeftFeatures(), nullptr);
    tracker->Track(3000, Frame(300, 0), cv::Mat());
    EXPECT_NE(tracker->LastLeftFeatures(), nullptr) << "half blank " << half_blank;
  }
  // No track left (a descriptor frame on a blank image found nothing): the next frame describes
  // at once, whatever the interval and the ratio.
  o.describe_below_tracked = 0.0;
  auto tracker = MakeOrb(o, Pinhole(), nullptr);
  EXPECT_TRUE(tracker->Track(0, cv::Mat(kH, kW, CV_8U, cv::Scalar(90)), cv::Mat()).features.empty());
  EXPECT_FALSE(tracker->Track(1000, Frame(0, 0), cv::Mat()).features.empty());
  EXPECT_NE(tracker->LastLeftFeatures(), nullptr);
  FrontendOptions bad = OrbOptions();
  bad.describe_interval = 0;
  EXPECT_THROW(MakeOrb(bad, Pinhole(), nullptr), ConfigError);
  bad = OrbOptions();
  bad.describe_below_tracked = 1.5;
  EXPECT_THROW(MakeOrb(bad, Pinhole(), nullptr), ConfigError);
}

// follow_equalization: the followed frames are darkened to 30 % and offset (the extractor sees
// them raw: equalization none). LK on the raw images is not gain invariant; on globally equalised
// images (a monotone intensity change leaves the equalised image nearly the same) it keeps the
// tracks at their true positions.
TEST(MatchingTracker, FollowEqualizationKeepsTracksThroughAGainChange) {
  FrontendOptions o = OrbOptions();
  o.equalization = "none";
  o.describe_interval = 100;
  std::map<std::string, int> kept;
  for (const std::string mode : {"same", "global"}) {
    o.follow_equalization = mode;
    auto tracker = MakeOrb(o, Pinhole(), nullptr);
    const FeatureFrame first = tracker->Track(0, Frame(0, 0), cv::Mat());
    ASSERT_GT(first.features.size(), 50u);
    cv::Mat dark;
    Frame(6, -4).convertTo(dark, CV_8U, 0.3, 20.0);
    const FeatureFrame f = tracker->Track(1000, dark, cv::Mat());
    EXPECT_EQ(tracker->LastLeftFeatures(), nullptr) << mode;  // a followed frame
    const Motion m = CompareFrames(first, f, Vec2(6, -4));
    kept[mode] = m.continued - m.off;
    if (mode == "global") {
      EXPECT_GE(m.continued, 0.9 * first.features.size());
      EXPECT_EQ(m.off, 0);
      EXPECT_LT(MedianOf(m.err), 0.2);
    }
  }
  EXPECT_LT(kept["same"], 0.7 * kept["global"]) << "raw LK kept " << kept["same"] << ", equalised " << kept["global"];
  FrontendOptions bad = OrbOptions();
  bad.follow_equalization = "gamma";
  EXPECT_THROW(MakeOrb(bad, Pinhole(), nullptr), ConfigError);
}

// learned.stereo_matching on descriptor frames (here every frame, describe_interval 1, refine_lk
// off): "descriptor" takes the right ORB keypoint matched (quantised to its pyramid level),
// "lk" follows the left point by LK and runs no extractor on the right image, "seeded" starts
// that LK at the match. Disparity 20 px exactly.
class CountingExtractor : public FeatureExtractor {
 public:
  CountingExtractor(std::unique_ptr<FeatureExtractor> inner, int* calls) : inner_(std::move(inner)), calls_(calls) {}
  std::string name() const override { return inner_->name(); }
  DescriptorType descriptor_type() const override { return inner_->descriptor_type(); }
  ExtractedFeatures Extract(const cv::Mat& gray, int max_features, const cv::Mat& mask) override {
    ++*calls_;
    return inner_->Extract(gray, max_features, mask);
  }

 private:
  std::unique_ptr<FeatureExtractor> inner_;
  int* calls_;
};

TEST(MatchingTracker, StereoMatchingByLkFindsExactDisparitiesWithoutRightExtraction) {
  const CameraCalibration cam0 = Pinhole(), cam1 = Pinhole(Vec3(0.1, 0.0, 0.0));
  std::map<std::string, double> median;
  std::map<std::string, int> stereo, total, calls;
  for (const std::string how : {"descriptor", "lk", "seeded"}) {
    FrontendOptions o = OrbOptions();
    o.learned.stereo_matching = how;
    MatchingTracker tracker(o, cam0, &cam1,
                            std::make_unique<CountingExtractor>(std::make_unique<OpenCvExtractor>("orb", o.descriptor), &calls[how]),
                            std::make_unique<BruteForceMatcher>(o.descriptor.ratio, false),
                            std::make_unique<BruteForceMatcher>(o.descriptor.ratio, false));
    std::vector<double> err;
    for (int k = 0; k < 4; ++k) {
      const FeatureFrame f = tracker.Track(1000 * k, Frame(5 * k, -3 * k), Frame(5 * k - 20, -3 * k));
      for (const auto& a : f.features) {
        ++total[how];
        if (!a.has_right) continue;
        ++stereo[how];
        err.push_back((a.uv1 - (a.uv0 - Vec2(20.0, 0.0))).norm());
        EXPECT_NEAR(a.xy1.x(), (a.uv1.x() - 320.0) / kF, 1e-9);
      }
    }
    median[how] = MedianOf(err);
    std::cout << how << ": stereo " << stereo[how] << " of " << total[how] << ", median disparity error "
              << median[how] << " px, extractor calls " << calls[how] << "\n";
  }
  EXPECT_GT(median["descriptor"], 0.3);  // the matched keypoints alone are not sub-pixel accurate
  EXPECT_LT(median["lk"], 0.05);
  EXPECT_LT(median["seeded"], 0.05);
  EXPECT_EQ(calls["lk"], 4);  // left images only
  EXPECT_EQ(calls["descriptor"], 8);
  EXPECT_EQ(calls["seeded"], 8);
  // LK from the left point finds a right observation for nearly every track (the texture is
  // everywhere), the descriptor match only where the right detector fired.
  EXPECT_GE(stereo["lk"], 0.9 * total["lk"]);
  EXPECT_GE(stereo["seeded"], 0.9 * total["seeded"]);
  FrontendOptions bad = OrbOptions();
  bad.learned.stereo_matching = "flow";
  EXPECT_THROW(MakeOrb(bad, cam0, &cam1), ConfigError);
}

}  // namespace
}  // namespace dkvins::frontend
