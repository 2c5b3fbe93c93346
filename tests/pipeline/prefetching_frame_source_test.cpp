// PrefetchingFrameSource: the frames of the source, in order and unchanged, whatever thread read
// them; a source's error arrives in its turn; stopping early neither hangs nor loses an error.
#include "pipeline/prefetching_frame_source.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <opencv2/core.hpp>

#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

// Frames 0..n-1, each image filled with its index; throws on frame `throw_at` (if >= 0).
class CountingSource : public FrameSource {
 public:
  CountingSource(int n, int throw_at = -1) : n_(n), throw_at_(throw_at) {}
  bool Next(FrameInput* out) override {
    if (next_ >= n_) return false;
    const int i = next_++;
    ++reads;
    if (i == throw_at_) throw std::runtime_error("frame " + std::to_string(i) + " is damaged");
    *out = FrameInput();
    out->t = 1000 + i;
    out->has_images = true;
    out->left = cv::Mat(4, 6, CV_8UC1, cv::Scalar(i));
    out->imu.push_back(ImuSample{out->t, Eigen::Vector3d::Constant(i), Eigen::Vector3d::Zero()});
    return true;
  }
  int size() const override { return n_; }
  const std::vector<CameraCalibration>& cameras() const override { return cameras_; }
  const ImuNoise& imu_noise() const override { return noise_; }
  bool has_imu() const override { return true; }
  std::atomic<int> reads{0};

 private:
  int n_, throw_at_, next_ = 0;
  std::vector<CameraCalibration> cameras_;
  ImuNoise noise_;
};

TEST(PrefetchingFrameSource, GivesEveryFrameInOrderAndUnchanged) {
  CountingSource source(50);
  PrefetchingFrameSource prefetch(source, 2);
  EXPECT_EQ(prefetch.size(), 50);
  FrameInput in;
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(prefetch.Next(&in)) << "frame " << i;
    EXPECT_EQ(in.t, 1000 + i);
    ASSERT_EQ(in.left.rows, 4);
    EXPECT_EQ(in.left.at<uchar>(3, 5), i);
    ASSERT_EQ(in.imu.size(), 1u);
    EXPECT_EQ(in.imu[0].gyro.x(), i);
  }
  EXPECT_FALSE(prefetch.Next(&in));
  EXPECT_FALSE(prefetch.Next(&in)) << "the end stays the end";
}

TEST(PrefetchingFrameSource, ReadsNoMoreThanItsDepthAhead) {
  CountingSource source(50);
  PrefetchingFrameSource prefetch(source, 2);
  EXPECT_EQ(source.reads.load(), 0) << "nothing is read before the first Next";
  FrameInput in;
  ASSERT_TRUE(prefetch.Next(&in));
  // The reader may hold one frame it could not queue yet, beside the two queued.
  for (int wait = 0; wait < 200 && source.reads.load() < 4; ++wait) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_LE(source.reads.load(), 1 + 2 + 1);
}

TEST(PrefetchingFrameSource, ASourceErrorIsThrownInItsTurn) {
  CountingSource source(10, /*throw_at=*/4);
  PrefetchingFrameSource prefetch(source, 3);
  FrameInput in;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(prefetch.Next(&in));
    EXPECT_EQ(in.t, 1000 + i);
  }
  try {
    prefetch.Next(&in);
    FAIL() << "frame 4's error was not thrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 4 is damaged");
  }
  EXPECT_FALSE(prefetch.Next(&in)) << "nothing after the error";
}

TEST(PrefetchingFrameSource, StoppingEarlyDoesNotWaitForTheRest) {
  CountingSource source(100000);
  {
    PrefetchingFrameSource prefetch(source, 2);
    FrameInput in;
    ASSERT_TRUE(prefetch.Next(&in));
  }  // the destructor stops the reader, which is blocked on the full queue
  EXPECT_LT(source.reads.load(), 10);
}

TEST(PrefetchingFrameSource, RealSliceImagesEqualTheDirectRead) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0/cam0/data.csv");
  const std::string micro = (test::SharedDir() / "data/euroc_v101_micro").string();
  EurocFrameSource direct(micro), ahead(micro);
  PrefetchingFrameSource prefetch(ahead, 2);
  FrameInput a, b;
  int frames = 0;
  while (direct.Next(&a)) {
    ASSERT_TRUE(prefetch.Next(&b)) << "frame " << frames;
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.imu.size(), b.imu.size());
    ASSERT_EQ(a.left.size(), b.left.size());
    EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0) << "frame " << frames;
    EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0) << "frame " << frames;
    ++frames;
  }
  EXPECT_FALSE(prefetch.Next(&b));
  EXPECT_GT(frames, 50);
}

}  // namespace
}  // namespace dkvins::pipeline
