// The loop-closing thread on its own: keyframes of a synthetic camera path that goes along a
// textured wall and comes back, with a drifting odometry (yaw and position, the 4 unobservable
// directions of VIO). Images are the wall's texture warped by the true plane homography, the
// keyframe features are corners with their 3D points on the wall in the odometry frame.
// Checked: loops are found and the corrected poses move toward the truth; synchronous
// (deterministic) and threaded processing end with the same result; shutting down with queued
// work neither hangs nor crashes.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "loop/loop_closer.h"
#include "loop/vocabulary.h"

namespace dkvins::loop {
namespace {

constexpr double kWallY = 4.0;        // the wall: plane y = 4 m, seen along +y
constexpr double kTexel = 0.004;      // m per texture pixel
constexpr int kSteps = 36;            // keyframes out, as many back

// A texture with many distinct corners: random rectangles and discs on smooth noise.
cv::Mat MakeTexture(std::mt19937* rng) {
  cv::Mat tex(1600, 2400, CV_8UC1);
  cv::randu(tex, 60, 190);
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 6.0);
  std::uniform_int_distribution<int> x(0, tex.cols - 1), y(0, tex.rows - 1), size(8, 40), grey(0, 255);
  for (int i = 0; i < 2500; ++i) {
    const cv::Point p(x(*rng), y(*rng));
    if (i % 2)
      cv::rectangle(tex, p, p + cv::Point(size(*rng), size(*rng)), cv::Scalar(grey(*rng)), cv::FILLED);
    else
      cv::circle(tex, p, size(*rng) / 2, cv::Scalar(grey(*rng)), cv::FILLED);
  }
  return tex;
}

// Wall point of texture pixel (u, v).
Vec3 WallPoint(double u, double v, const cv::Mat& tex) {
  return Vec3((u - tex.cols / 2.0) * kTexel, kWallY, -(v - tex.rows / 2.0) * kTexel + 1.5);
}

struct Keyframe {
  SE3 T_true, T_odom;
  KeyframeData data;
  cv::Mat image;
};

class LoopCloserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(7);
    texture_ = MakeTexture(&rng);
    CameraIntrinsics in;
    in.distortion = DistortionModel::kNone;
    in.coeffs.clear();
    cam_.camera = Camera(in);  // body = camera
    // Camera axes in the world: x right (world x), y down (-z), z forward (+y).
    Mat3 R0;
    R0 << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    // Path: 36 steps of 4 cm along x (with a little yaw), then back the same way.
    const SE3 T_drift_step(so3::ExpQuat(Vec3(0, 0, 0.003)), Vec3(0.004, -0.003, 0.002));
    SE3 drift;
    FeatureId next_id = 0;
    for (int k = 0; k < 2 * kSteps; ++k) {
      const int s = k < kSteps ? k : 2 * kSteps - 1 - k;
      const double yaw = 0.08 * std::sin(0.3 * s);
      Keyframe kf;
      kf.T_true = SE3(Mat3(Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix() * R0),
                      Vec3(0.04 * s, 0.03 * std::sin(0.2 * s), 1.5));
      // Odometry: drifts in yaw and translation (world frame), exact at the start.
      kf.T_odom = SE3(Mat3(drift.R() * kf.T_true.R()), Vec3(drift.R() * kf.T_true.t() + drift.t()));
      drift = SE3(Mat3(T_drift_step.R() * drift.R()), Vec3(drift.t() + T_drift_step.t()));
      kf.image = Render(kf.T_true);
      kf.data.t = static_cast<Timestamp>(k + 1) * 200'000'000;  // 5 keyframes/s
      kf.data.T_W_B = kf.T_odom;
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(kf.image, corners, 150, 0.01, 25);
      for (const auto& c : corners) {
        KeyframeFeature f;
        f.id = next_id++;
        f.uv0 = Vec2(c.x, c.y);
        if (!cam_.camera.UndistortToNormalized(f.uv0, &f.xy0)) continue;
        // Depth from the wall; the estimator's points live in the odometry frame.
        const Vec3 ray_W = kf.T_true.R() * Vec3(f.xy0.x(), f.xy0.y(), 1.0);
        const Vec3 p_true = kf.T_true.t() + ray_W * ((kWallY - kf.T_true.t().y()) / ray_W.y());
        f.has_point = true;
        f.p_W = kf.T_odom * (kf.T_true.Inverse() * p_true);
        kf.data.features.push_back(f);
      }
      keyframes_.push_back(std::move(kf));
    }
    // Vocabulary from every 4th image.
    KeyframeDescriber describer{frontend::FrontendOptions{}};
    std::vector<DescriptorSet> docs;
    for (size_t k = 0; k < keyframes_.size(); k += 4) docs.push_back(describer.Describe(keyframes_[k].image).descriptors);
    VocabularyOptions vo;
    vo.k = 8;
    vo.levels = 3;
    vo.descriptor_name = "orb";
    voc_ = std::make_shared<const Vocabulary>(Vocabulary::Train(docs, vo));
    options_.enabled = true;
    options_.exclude_recent_s = 0.0;
    options_.detector.exclude_recent = 12;
    options_.describer.extra_fast_corners = 150;
  }

  // The wall seen from T_W_C (true pose), through the pinhole: texture -> image homography.
  cv::Mat Render(const SE3& T_W_C) const {
    const SE3 T_C_W = T_W_C.Inverse();
    const Mat3 K = cam_.camera.K();
    // Wall point of texture (u, v, 1): A (u, v, 1); camera point T_C_W * that.
    Mat3 A;
    A.col(0) = WallPoint(1, 0, texture_) - WallPoint(0, 0, texture_);
    A.col(1) = WallPoint(0, 1, texture_) - WallPoint(0, 0, texture_);
    A.col(2) = WallPoint(0, 0, texture_);
    Mat3 M = T_C_W.R() * A;
    M.col(2) += T_C_W.t();
    const Mat3 H = K * M;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    cv::Mat img;
    cv::warpPerspective(texture_, img, Hcv, cv::Size(cam_.camera.intrinsics().width, cam_.camera.intrinsics().height), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                        cv::Scalar(128));
    return img;
  }

  std::unique_ptr<LoopCloser> Feed(bool deterministic, LoopOptions o) const {
    o.threaded = !deterministic;
    auto closer = std::make_unique<LoopCloser>(o, cam_, frontend::FrontendOptions{}, voc_, deterministic);
    for (const auto& kf : keyframes_) closer->AddKeyframe(kf.data, kf.image, kf.data.t);
    return closer;
  }

  cv::Mat texture_;
  CameraCalibration cam_;
  std::vector<Keyframe> keyframes_;
  std::shared_ptr<const Vocabulary> voc_;
  LoopOptions options_;
};

TEST_F(LoopCloserTest, RevisitIsFoundAndCorrectsTheDrift) {
  auto closer = Feed(true, options_);
  closer->Finish();
  const auto st = closer->stats();
  std::cout << st.keyframes << " keyframes, " << st.candidates << " candidates, " << st.loops_applied
            << " loops applied, " << st.rejected << " rejected\n";
  ASSERT_EQ(st.keyframes, 2 * kSteps);
  ASSERT_GE(st.loops_applied, 3);
  // Every accepted loop measured the true relative pose (one wall: any overlap is a true loop).
  for (const auto& l : st.loops) {
    const SE3 truth = keyframes_[l.candidate].T_true.Inverse() * keyframes_[l.query].T_true;
    EXPECT_LT((l.T_candidate_query.t() - truth.t()).norm(), 0.03) << l.query << " -> " << l.candidate;
  }
  const Trajectory corrected = closer->CorrectedKeyframes();
  ASSERT_EQ(corrected.size(), keyframes_.size());
  double odom_err = 0, loop_err = 0;
  for (size_t k = kSteps; k < keyframes_.size(); ++k) {  // the way back, where the drift is largest
    odom_err += (keyframes_[k].T_odom.t() - keyframes_[k].T_true.t()).norm();
    loop_err += (corrected[k].T_W_B.t() - keyframes_[k].T_true.t()).norm();
  }
  odom_err /= kSteps;
  loop_err /= kSteps;
  std::cout << "way back: odometry error " << odom_err << " m, loop-corrected " << loop_err << " m\n";
  EXPECT_GT(odom_err, 0.15);
  EXPECT_LT(loop_err, 0.3 * odom_err);
  // The last keyframe (back at the start) is corrected in yaw too.
  const SE3& last = corrected.back().T_W_B;
  EXPECT_LT(std::abs(ZAngle(last.R() * keyframes_.back().T_true.R().transpose())),
            0.3 * std::abs(ZAngle(keyframes_.back().T_odom.R() * keyframes_.back().T_true.R().transpose())));
  // Correct() of an odometry pose between keyframes applies the latest keyframe's correction.
  const auto c = closer->Correct(keyframes_.back().data.t + 1, keyframes_.back().T_odom);
  ASSERT_TRUE(c);
  EXPECT_LT((c->t() - last.t()).norm(), 1e-9);
}

TEST_F(LoopCloserTest, ThreadedEqualsSynchronous) {
  auto sync = Feed(true, options_);
  auto threaded = Feed(false, options_);
  sync->Finish();
  threaded->Finish();
  const auto a = sync->CorrectedKeyframes(), b = threaded->CorrectedKeyframes();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t, b[k].t);
    EXPECT_LT((a[k].T_W_B.t() - b[k].T_W_B.t()).norm(), 1e-6) << "keyframe " << k;
    EXPECT_LT(so3::Log(Mat3(a[k].T_W_B.R().transpose() * b[k].T_W_B.R())).norm(), 1e-6) << "keyframe " << k;
  }
  EXPECT_EQ(sync->stats().loops_applied, threaded->stats().loops_applied);
  EXPECT_GE(sync->stats().loops_applied, 1);
}

TEST_F(LoopCloserTest, ShutdownWithQueuedWorkNeitherHangsNorCrashes) {
  // Destroyed right after queueing everything: the destructor drains the queue and joins.
  { auto closer = Feed(false, options_); }
  // Finish is idempotent; keyframes after it are ignored; readers work at any time.
  auto closer = Feed(false, options_);
  (void)closer->CorrectedKeyframes();  // while the worker runs
  closer->Finish();
  closer->Finish();
  const int n = closer->stats().keyframes;
  EXPECT_EQ(n, 2 * kSteps);
  closer->AddKeyframe(keyframes_.front().data, keyframes_.front().image, 0);
  EXPECT_EQ(closer->stats().keyframes, n);
}

}  // namespace
}  // namespace dkvins::loop
