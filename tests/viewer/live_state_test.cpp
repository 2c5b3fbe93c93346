// The viewer's per-client latest-value mailbox (viewer/live_state.h).
#include "viewer/live_state.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace dkvins::viewer {
namespace {

pipeline::ObservedFrame Frame(int i, bool with_pose = true) {
  pipeline::ObservedFrame f;
  f.t = static_cast<Timestamp>(i) * 50'000'000;
  f.index = i;
  if (with_pose) f.T_W_B = SE3(Quat::Identity(), Vec3(0.1 * i, 0, 0));
  f.features.push_back({static_cast<FeatureId>(i), 10.f, 20.f, i, true});
  return f;
}

TEST(LiveState, SlowClientSeesOnlyTheNewestFrameAndCountsTheDrops) {
  LiveState s;
  ClientCursor c;
  s.OnFrame(Frame(1));
  EXPECT_EQ(s.TakeDelta(&c).frame->index, 1);
  for (int i = 2; i <= 100; ++i) s.OnFrame(Frame(i));
  const LiveDelta d = s.TakeDelta(&c);
  ASSERT_TRUE(d.frame.has_value());
  EXPECT_EQ(d.frame->index, 100);
  EXPECT_EQ(c.frames_dropped, 98u);  // frames 2..99 were never sent to this client
  EXPECT_EQ(s.frames_dropped_total(), 98u);
}

TEST(LiveState, TrajectoryReachesEverySlowClientWholeAndInOrder) {
  LiveState s;
  ClientCursor c;
  s.OnFrame(Frame(0, false));  // before initialization: no trajectory point
  for (int i = 1; i <= 30; ++i) s.OnFrame(Frame(i));
  LiveDelta d = s.TakeDelta(&c, 20);
  EXPECT_EQ(d.trajectory_from, 0u);
  ASSERT_EQ(d.trajectory.size(), 20u);  // capped per message
  EXPECT_NEAR(d.trajectory.front().T_W_B.t().x(), 0.1, 1e-12);
  for (int i = 31; i <= 35; ++i) s.OnFrame(Frame(i));
  d = s.TakeDelta(&c, 20);
  EXPECT_EQ(d.trajectory_from, 20u);
  ASSERT_EQ(d.trajectory.size(), 15u);
  EXPECT_NEAR(d.trajectory.back().T_W_B.t().x(), 3.5, 1e-12);
  EXPECT_EQ(c.trajectory_sent, s.TrajectorySize());
}

TEST(LiveState, FinishedIsSentOnceAfterTheLastTrajectoryPoint) {
  LiveState s;
  ClientCursor c;
  for (int i = 1; i <= 10; ++i) s.OnFrame(Frame(i));
  s.OnFinished({{1, SE3()}});
  LiveDelta d = s.TakeDelta(&c, 4);
  EXPECT_FALSE(d.finished_trajectory_loop.has_value());  // 6 points still to send
  d = s.TakeDelta(&c, 4);
  EXPECT_FALSE(d.finished_trajectory_loop.has_value());
  d = s.TakeDelta(&c, 4);
  ASSERT_TRUE(d.finished_trajectory_loop.has_value());
  EXPECT_EQ(d.finished_trajectory_loop->size(), 1u);
  EXPECT_TRUE(s.TakeDelta(&c).Empty());
}

TEST(LiveState, KeyframesAccumulateAcrossWindowsAtTheirNewestPose) {
  LiveState s;
  ClientCursor c;
  pipeline::ObservedWindow w;
  w.keyframes = {{1, SE3()}, {2, SE3()}};
  s.OnWindow(w);
  w.keyframes = {{2, SE3(Quat::Identity(), Vec3(1, 0, 0))}, {3, SE3()}};  // 1 left the window
  s.OnWindow(w);
  const LiveDelta d = s.TakeDelta(&c);
  ASSERT_TRUE(d.window.has_value());
  ASSERT_EQ(d.window->keyframes.size(), 3u);
  EXPECT_NEAR(d.window->keyframes[1].T_W_B.t().x(), 1.0, 1e-12);
}

TEST(LiveState, WaitForChangeWakesOnAFrameAndTimesOutWithout) {
  LiveState s;
  ClientCursor c;
  EXPECT_FALSE(s.WaitForChange(c, std::chrono::milliseconds(20)));
  std::thread pipeline([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    s.OnFrame(Frame(1));
  });
  EXPECT_TRUE(s.WaitForChange(c, std::chrono::seconds(10)));
  pipeline.join();
}

TEST(LiveState, FrameKeepsTheImageBufferWithoutCopyingIt) {
  LiveState s;
  pipeline::ObservedFrame f = Frame(1);
  f.left = cv::Mat(48, 64, CV_8UC1, cv::Scalar(7));
  s.OnFrame(f);
  std::uint64_t version = 0;
  const cv::Mat img = s.LatestImage(&version);
  EXPECT_EQ(img.data, f.left.data);  // shared, not copied on the pipeline's thread
  EXPECT_EQ(version, 1u);
  ClientCursor c;
  const LiveDelta d = s.TakeDelta(&c);
  EXPECT_EQ(d.image_width, 64);
  EXPECT_TRUE(d.frame->left.empty());  // the stream carries no pixels (see /api/image.jpg)
}

}  // namespace
}  // namespace dkvins::viewer
