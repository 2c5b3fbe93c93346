#include "loop/keyframe_describer.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/euroc_dataset.h"
#include "support/test_paths.h"

namespace dkvins::loop {
namespace {

cv::Mat MicroImage(int index) {
  const io::EurocDataset ds = io::EurocDataset::Open((test::SharedDir() / "data/euroc_v101_micro").string());
  cv::Mat left;
  EXPECT_TRUE(ds.LoadImages(ds.frames().at(static_cast<std::size_t>(index)), &left, nullptr));
  return left;
}

std::vector<TrackedFeature> Corners(const cv::Mat& img, int n) {
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(img, pts, n, 0.01, 20.0);
  std::vector<TrackedFeature> out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    TrackedFeature f;
    f.id = 1000 + i;
    f.uv0 = Vec2(pts[i].x, pts[i].y);
    out.push_back(f);
  }
  return out;
}

TEST(KeyframeDescriber, KltTrackedCornersPlusFastCorners) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const cv::Mat img = MicroImage(10);
  std::vector<TrackedFeature> tracked = Corners(img, 150);
  ASSERT_GT(tracked.size(), 100u);
  TrackedFeature edge;  // its ORB patch leaves the image: dropped
  edge.id = 7;
  edge.uv0 = Vec2(3.0, 200.0);
  tracked.insert(tracked.begin() + 5, edge);
  frontend::FrontendOptions fo;  // klt
  const KeyframeDescriber d(fo);
  EXPECT_EQ(d.name(), "orb");
  const KeyframeDescriptors k = d.Describe(img, tracked);
  EXPECT_EQ(k.descriptors.bits(), 256);
  ASSERT_EQ(k.descriptors.size(), k.size());
  ASSERT_EQ(k.tracked_index.size(), k.size());
  int n_tracked = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const int t = k.tracked_index[i];
    if (t < 0) continue;
    ++n_tracked;
    EXPECT_NE(t, 5);
    EXPECT_EQ(k.feature_ids[i], tracked[static_cast<std::size_t>(t)].id);
    EXPECT_NEAR(k.keypoints[i].pt.x, tracked[static_cast<std::size_t>(t)].uv0.x(), 1e-3);
    EXPECT_NEAR(k.keypoints[i].pt.y, tracked[static_cast<std::size_t>(t)].uv0.y(), 1e-3);
  }
  EXPECT_EQ(n_tracked, k.NumTracked());
  // Exactly the tracked corners at least 19 px inside the image are kept.
  int inside = 0;
  for (const TrackedFeature& f : tracked)
    inside += f.uv0.x() >= 19 && f.uv0.y() >= 19 && f.uv0.x() < img.cols - 19 && f.uv0.y() < img.rows - 19;
  EXPECT_EQ(n_tracked, inside);
  EXPECT_GE(n_tracked, static_cast<int>(tracked.size()) - 15);
  EXPECT_LE(static_cast<int>(k.size()) - n_tracked, 500);
  EXPECT_GE(static_cast<int>(k.size()) - n_tracked, 400);  // the EuRoC room has plenty of FAST corners
  // Deterministic.
  const KeyframeDescriptors again = d.Describe(img, tracked);
  EXPECT_EQ(again.descriptors, k.descriptors);
  EXPECT_EQ(again.tracked_index, k.tracked_index);
}

TEST(KeyframeDescriber, DescriptorsFollowTheImageContent) {
  // A shifted copy of the image described at the shifted corners gives the same bits (BRIEF at
  // angle 0 is translation invariant for integer shifts away from the border).
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const cv::Mat img = MicroImage(20);
  cv::Mat shifted = cv::Mat::zeros(img.size(), img.type());
  img(cv::Rect(0, 0, img.cols - 40, img.rows - 24)).copyTo(shifted(cv::Rect(40, 24, img.cols - 40, img.rows - 24)));
  std::vector<TrackedFeature> a;
  for (const TrackedFeature& f : Corners(img, 150))
    if (f.uv0.x() > 60 && f.uv0.y() > 60 && f.uv0.x() < img.cols - 100 && f.uv0.y() < img.rows - 80) a.push_back(f);
  ASSERT_GT(a.size(), 40u);
  std::vector<TrackedFeature> b = a;
  for (TrackedFeature& f : b) f.uv0 += Vec2(40, 24);
  KeyframeDescriberOptions o;
  o.extra_fast_corners = 0;
  const KeyframeDescriber d(frontend::FrontendOptions{}, o);
  const KeyframeDescriptors ka = d.Describe(img, a), kb = d.Describe(shifted, b);
  ASSERT_EQ(ka.size(), a.size());
  ASSERT_EQ(kb.size(), b.size());
  int same = 0;
  for (std::size_t i = 0; i < ka.size(); ++i) same += ka.descriptors.Distance(i, i) == 0 &&
                                                     HammingDistance(ka.descriptors[i], kb.descriptors[i], 4) == 0;
  EXPECT_GE(same, static_cast<int>(a.size()) - 2);
  // Unrelated corners differ a lot.
  EXPECT_GT(HammingDistance(ka.descriptors[0], ka.descriptors[1], 4), 40);
}

// A small real extractor with float descriptors: FAST corners, ORB bits as +-1 floats. It
// exercises the binarization and the tracked-feature association of the extractor path.
class FloatOrbExtractor : public frontend::FeatureExtractor {
 public:
  std::string name() const override { return "float-orb"; }
  frontend::DescriptorType descriptor_type() const override { return frontend::DescriptorType::kFloat; }
  frontend::ExtractedFeatures Extract(const cv::Mat& gray, int max_features, const cv::Mat&) override {
    frontend::ExtractedFeatures f;
    cv::Ptr<cv::ORB> orb = cv::ORB::create(max_features);
    cv::Mat bin;
    orb->detectAndCompute(gray, cv::noArray(), f.keypoints, bin);
    f.descriptors.create(bin.rows, 256, CV_32F);
    for (int r = 0; r < bin.rows; ++r)
      for (int c = 0; c < 256; ++c)
        f.descriptors.at<float>(r, c) = (bin.at<unsigned char>(r, c / 8) >> (c % 8)) & 1 ? 0.1f : -0.1f;
    f.type = frontend::DescriptorType::kFloat;
    f.image_size = gray.size();
    last_binary = bin;
    return f;
  }
  cv::Mat last_binary;
};

TEST(KeyframeDescriber, ExtractorPathBinarizesAndAssociatesTrackedFeatures) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const cv::Mat img = MicroImage(30);
  auto ext = std::make_unique<FloatOrbExtractor>();
  FloatOrbExtractor* raw = ext.get();
  KeyframeDescriberOptions o;
  o.max_extracted_features = 300;
  const KeyframeDescriber d(std::move(ext), o);
  EXPECT_EQ(d.name(), "float-orb");
  const KeyframeDescriptors plain = d.Describe(img);
  ASSERT_GT(plain.size(), 100u);
  EXPECT_EQ(plain.descriptors.bits(), 256);
  EXPECT_EQ(cv::norm(plain.descriptors.ToMat(), raw->last_binary, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(plain.NumTracked(), 0);
  // Tracked features 0.7 px from keypoints 3 and 50, and one far from every keypoint.
  std::vector<TrackedFeature> tracked(3);
  tracked[0].id = 11;
  tracked[0].uv0 = Vec2(plain.keypoints[3].pt.x + 0.7, plain.keypoints[3].pt.y);
  tracked[1].id = 12;
  tracked[1].uv0 = Vec2(plain.keypoints[50].pt.x, plain.keypoints[50].pt.y - 0.7);
  tracked[2].id = 13;
  tracked[2].uv0 = Vec2(-50, -50);
  const KeyframeDescriptors k = d.Describe(img, tracked);
  ASSERT_EQ(k.size(), plain.size());
  EXPECT_EQ(k.NumTracked(), 2);
  EXPECT_EQ(k.tracked_index[3], 0);
  EXPECT_EQ(k.feature_ids[3], 11u);
  EXPECT_EQ(k.tracked_index[50], 1);
  EXPECT_EQ(k.feature_ids[50], 12u);
}

// Front-end features handed in (loop.reuse_frontend_features): used as they are, the
// extractor is not run again.
TEST(KeyframeDescriber, GivenFrontendFeaturesAreUsedWithoutExtracting) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const cv::Mat img = MicroImage(30);
  auto ext = std::make_unique<FloatOrbExtractor>();
  FloatOrbExtractor* raw = ext.get();
  const KeyframeDescriber d(std::move(ext));
  frontend::ExtractedFeatures given = raw->Extract(img, 120, cv::Mat());
  ASSERT_GT(given.size(), 50);
  const cv::Mat given_binary = raw->last_binary.clone();
  raw->last_binary.release();
  std::vector<TrackedFeature> tracked(1);
  tracked[0].id = 7;
  tracked[0].uv0 = Vec2(given.keypoints[10].pt.x, given.keypoints[10].pt.y);
  const KeyframeDescriptors k = d.Describe(img, tracked, &given);
  EXPECT_TRUE(raw->last_binary.empty());  // not extracted again
  ASSERT_EQ(k.size(), static_cast<std::size_t>(given.size()));
  EXPECT_EQ(cv::norm(k.descriptors.ToMat(), given_binary, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(k.keypoints[10].pt, given.keypoints[10].pt);
  EXPECT_EQ(k.NumTracked(), 1);
  EXPECT_EQ(k.feature_ids[10], 7u);
  // Features of another image size are an error, not a silent mismatch.
  given.image_size = cv::Size(img.cols / 2, img.rows);
  EXPECT_THROW(d.Describe(img, tracked, &given), DataError);
}

// The front-end's features carry the track of each keypoint (ExtractedFeatures::track_ids):
// the association follows them, not the distance. Keypoint 20 is track 7's, although track 8
// sits on keypoint 30 and another keypoint may lie closer to track 7's pixel; a track id the
// keyframe does not hold (9) and keypoints of no track (0) stay untracked.
TEST(KeyframeDescriber, FrontendFeaturesAreAssociatedByTheirTrackIds) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const cv::Mat img = MicroImage(30);
  auto ext = std::make_unique<FloatOrbExtractor>();
  FloatOrbExtractor* raw = ext.get();
  const KeyframeDescriber d(std::move(ext));
  frontend::ExtractedFeatures given = raw->Extract(img, 120, cv::Mat());
  ASSERT_GT(given.size(), 50);
  given.track_ids.assign(given.keypoints.size(), 0);
  given.track_ids[20] = 7;
  given.track_ids[30] = 8;
  given.track_ids[40] = 9;
  std::vector<TrackedFeature> tracked(2);
  tracked[0].id = 8;  // at keypoint 30's pixel
  tracked[0].uv0 = Vec2(given.keypoints[30].pt.x, given.keypoints[30].pt.y);
  tracked[1].id = 7;  // 5 px from keypoint 20: outside the radius a fresh extraction would use
  tracked[1].uv0 = Vec2(given.keypoints[20].pt.x + 5.0, given.keypoints[20].pt.y);
  const KeyframeDescriptors k = d.Describe(img, tracked, &given);
  ASSERT_EQ(k.size(), static_cast<std::size_t>(given.size()));
  EXPECT_EQ(k.NumTracked(), 2);
  EXPECT_EQ(k.tracked_index[30], 0);
  EXPECT_EQ(k.feature_ids[30], 8u);
  EXPECT_EQ(k.tracked_index[20], 1);
  EXPECT_EQ(k.feature_ids[20], 7u);
  EXPECT_EQ(k.tracked_index[40], -1);
  // Without the ids (keypoints of an extraction) the same input associates by the radius.
  given.track_ids.clear();
  const KeyframeDescriptors r = d.Describe(img, tracked, &given);
  EXPECT_EQ(r.feature_ids[30], 8u);
  EXPECT_EQ(r.tracked_index[20], -1);
}

TEST(KeyframeDescriber, BadInput) {
  const KeyframeDescriber d{frontend::FrontendOptions{}};
  EXPECT_THROW(d.Describe(cv::Mat()), DataError);
  EXPECT_THROW(d.Describe(cv::Mat::zeros(100, 100, CV_32F)), DataError);
  EXPECT_TRUE(d.Describe(cv::Mat::zeros(100, 100, CV_8U)).descriptors.empty());  // no corners
  frontend::FrontendOptions fo;
  fo.tracker = "no-such-frontend";
  EXPECT_THROW(KeyframeDescriber{fo}, ConfigError);
  KeyframeDescriberOptions o;
  o.extra_fast_corners = -1;
  EXPECT_THROW((KeyframeDescriber{frontend::FrontendOptions{}, o}), ConfigError);
}

}  // namespace
}  // namespace dkvins::loop
