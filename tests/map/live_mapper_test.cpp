// The live mapper (map.enabled in dkvins run): keyframes handed on from another thread are
// seeded and trained in the background; a full queue drops keyframes instead of blocking the
// caller; Finish follows the loop-corrected poses. Scene: a textured plane seen by a rectified
// stereo pair moving sideways (as in map_builder_test.cpp).
#include "map/live_mapper.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <map>

#include "map/photometric_loss.h"
#include "map/rasterizer.h"

namespace dkvins::map {
namespace {

constexpr double kFx = 100, kBaseline = 0.1, kZ = 0.5;
constexpr int kW = 96, kH = 64, kMargin = 80;

struct PlaneScene {
  cv::Mat texture;
  PlaneScene() {
    texture.create(kH, kW + 2 * kMargin, CV_8UC1);
    cv::RNG rng(5);
    rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.0);
    cv::normalize(texture, texture, 20, 235, cv::NORM_MINMAX);
  }
  static Timestamp Time(int i) { return i * 50'000'000LL; }
  static int Shift(int i) { return -6 * i; }
  static SE3 Pose(int i) { return SE3(Quat::Identity(), Vec3(Shift(i) * kZ / kFx, 0, 0)); }
  cv::Mat Left(int i) const { return texture(cv::Rect(kMargin + Shift(i), 0, kW, kH)).clone(); }
  cv::Mat Right(int i) const { return texture(cv::Rect(kMargin + Shift(i) + 20, 0, kW, kH)).clone(); }
  bool Load(Timestamp t, cv::Mat* l, cv::Mat* r) const {
    const int i = static_cast<int>(t / 50'000'000LL);
    *l = Left(i);
    *r = Right(i);
    return true;
  }
};

StereoRectifier Rectified() {  // no maps: the pair is already rectified
  StereoRectifier r;
  r.pinhole = {kFx, kFx, 47.5, 31.5, kW, kH};
  r.baseline = kBaseline;
  r.T_B_C = SE3::Identity();
  r.out_size = cv::Size(kW, kH);
  return r;
}

LiveMapOptions SmallOptions() {
  LiveMapOptions o;
  o.enabled = true;
  o.keyframe_stride = 1;
  o.final_iterations = 60;
  o.nice = 0;
  o.grid_step = 2;
  o.seed_size = 0.5;
  o.queue_capacity = 16;
  o.scene_extent_m = 1.0;
  return o;
}

double PsnrAt(const GaussianSet& set, const SE3& T_W_C, const cv::Mat& image) {
  View v;
  v.pinhole = Rectified().pinhole;
  v.T_C_W = T_W_C.Inverse();
  Image out = Render(set, v, RasterOptions{}).image;
  for (double& x : out.data) x = std::clamp(x, 0.0, 1.0);
  return Psnr(out, ImageFromMat(image));
}

TEST(MapLiveMapper, KeyframesFromAnotherThreadBuildAMapThatRendersAnUnseenView) {
  const PlaneScene scene;
  LiveMapper mapper(SmallOptions(), Rectified(), [&](Timestamp t, cv::Mat* l, cv::Mat* r) { return scene.Load(t, l, r); });
  for (int i = 0; i < 12; ++i)
    if (i != 5) mapper.AddKeyframe(PlaneScene::Time(i), PlaneScene::Pose(i));
  const GaussianSet& set = mapper.Finish({});
  const LiveMapStats s = mapper.stats();
  EXPECT_EQ(s.mapped, 11);
  EXPECT_EQ(s.dropped, 0);
  EXPECT_GT(s.seeded, 500u);
  EXPECT_EQ(s.final_iterations, 60);
  EXPECT_GT(PsnrAt(set, PlaneScene::Pose(5), scene.Left(5)), 25.0);  // frame 5 was never given
}

TEST(MapLiveMapper, FullQueueDropsKeyframesInsteadOfWaiting) {
  const PlaneScene scene;
  std::atomic<bool> entered{false}, release{false};
  LiveMapOptions o = SmallOptions();
  o.queue_capacity = 2;
  o.final_iterations = 0;
  LiveMapper mapper(o, Rectified(), [&](Timestamp t, cv::Mat* l, cv::Mat* r) {
    entered = true;
    while (!release) std::this_thread::yield();  // the mapper thread is busy with this keyframe
    return scene.Load(t, l, r);
  });
  mapper.AddKeyframe(PlaneScene::Time(0), PlaneScene::Pose(0));
  while (!entered) std::this_thread::yield();
  for (int i = 1; i <= 5; ++i) mapper.AddKeyframe(PlaneScene::Time(i), PlaneScene::Pose(i));  // 2 fit
  EXPECT_EQ(mapper.stats().dropped, 3);
  release = true;
  mapper.Finish({});
  EXPECT_EQ(mapper.stats().mapped, 3);
}

TEST(MapLiveMapper, FinishMovesTheMapToTheLoopCorrectedPoses) {
  const PlaneScene scene;
  LiveMapper mapper(SmallOptions(), Rectified(), [&](Timestamp t, cv::Mat* l, cv::Mat* r) { return scene.Load(t, l, r); });
  const SE3 D(Quat(Eigen::AngleAxisd(0.2, Vec3(0.3, 1, 0).normalized())), Vec3(0.3, -0.1, 0.2));
  Trajectory corrected;
  for (int i = 0; i < 12; ++i) {
    mapper.AddKeyframe(PlaneScene::Time(i), PlaneScene::Pose(i));
    corrected.push_back({PlaneScene::Time(i), D * PlaneScene::Pose(i)});
  }
  const GaussianSet& set = mapper.Finish(corrected);
  EXPECT_GT(mapper.stats().moved_by_loop, 500u);
  EXPECT_GT(PsnrAt(set, D * PlaneScene::Pose(4), scene.Left(4)), 25.0);
  EXPECT_LT(PsnrAt(set, PlaneScene::Pose(4), scene.Left(4)), 15.0);  // the old pose no longer fits
}

TEST(MapLiveMapper, LowerThisThreadPrioritySetsSchedIdleOrTheNiceness) {
  int policy_idle = -1, policy_nice = -1, niceness = -1;
  bool idle = false, not_idle = true;
  std::thread([&] {
    LiveMapOptions o;
    idle = LowerThisThreadPriority(o);
    policy_idle = sched_getscheduler(0);
  }).join();
  std::thread([&] {
    LiveMapOptions o;
    o.idle_priority = false;
    o.nice = 7;
    not_idle = LowerThisThreadPriority(o);
    policy_nice = sched_getscheduler(0);
    niceness = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  }).join();
  EXPECT_TRUE(idle);
  EXPECT_EQ(policy_idle, SCHED_IDLE);
  EXPECT_FALSE(not_idle);
  EXPECT_EQ(policy_nice, SCHED_OTHER);
  EXPECT_EQ(niceness, 7);
}

TEST(MapLiveMapper, MapperThreadRunsUnderSchedIdleByDefault) {
  const PlaneScene scene;
  LiveMapOptions o = SmallOptions();
  o.final_iterations = 0;
  LiveMapper mapper(o, Rectified(), [&](Timestamp t, cv::Mat* l, cv::Mat* r) { return scene.Load(t, l, r); });
  mapper.AddKeyframe(PlaneScene::Time(0), PlaneScene::Pose(0));
  mapper.Finish({});
  EXPECT_TRUE(mapper.stats().idle_scheduled);
}

// map.loop_evaluation: the plane is flown twice, 12 s apart (frame i + 12 revisits frame i); the
// frames of trajectory_loop that were not mapped and revisit the place (here only frame 16,
// every 8th frame being a candidate) are scored before and after a rigid loop correction, which
// the map follows exactly (moved = before), and after the final iterations with and without it.
TEST(MapLiveMapper, LoopEvaluationScoresTheRevisitedFramesThatWereNotMapped) {
  const PlaneScene scene;
  LiveMapOptions o = SmallOptions();
  o.loop_evaluation = true;
  o.queue_capacity = 32;
  constexpr Timestamp kSecond = 1'000'000'000LL;
  LiveMapper mapper(o, Rectified(), [&](Timestamp t, cv::Mat* l, cv::Mat* r) {
    return scene.Load(PlaneScene::Time(static_cast<int>(t / kSecond) % 12), l, r);
  });
  const SE3 D(Quat(Eigen::AngleAxisd(0.05, Vec3::UnitY())), Vec3(0.02, -0.01, 0.0));
  Trajectory corrected;
  for (int i = 0; i < 24; ++i) {
    if (i != 16) mapper.AddKeyframe(i * kSecond, PlaneScene::Pose(i % 12));
    corrected.push_back({i * kSecond, D * PlaneScene::Pose(i % 12)});
  }
  mapper.Finish(corrected);
  const LiveMapStats s = mapper.stats();
  EXPECT_EQ(s.mapped, 23);
  EXPECT_EQ(s.loop_before.frames, 1);
  EXPECT_GT(s.loop_before.psnr, 20.0);
  // Not bit-equal: the plane's splats sit at one depth, and after the rotation rounding breaks
  // their depth ties in another order (measured: 0.015 dB apart).
  EXPECT_NEAR(s.loop_deformed.psnr, s.loop_before.psnr, 0.05);
  EXPECT_EQ(s.loop_control.frames, 1);
  EXPECT_EQ(s.loop_refined.frames, 1);
  EXPECT_GT(s.loop_refined.psnr, s.loop_before.psnr - 0.5);
}

}  // namespace
}  // namespace dkvins::map
