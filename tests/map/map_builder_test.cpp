// The map builder end to end on a textured plane seen by a rectified stereo pair moving left:
// held-out frames (never trained on) are rendered close to their images. (The left image's
// first `disparity` columns have no match in the right one; later frames seed them.)
#include "map/map_builder.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "map/stereo_rectify.h"

namespace dkvins::map {
namespace {

constexpr double kFx = 100, kBaseline = 0.1;
const Pinhole kPinhole{kFx, kFx, 47.5, 31.5, 96, 64};

std::vector<MapFrame> StereoPlaneFrames() {
  const double fx = kFx, z = 0.5;  // disparity 20 px; 1 px shift = 5 mm of motion
  const int w = 96, h = 64, margin = 80;
  cv::Mat tex(h, w + 2 * margin, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 2.0);
  cv::normalize(tex, tex, 20, 235, cv::NORM_MINMAX);
  std::vector<MapFrame> frames;
  for (int i = 0; i < 13; ++i) {
    const int shift = -6 * i;  // camera moves by shift * z / fx along x
    MapFrame f;
    f.t = i * 50'000'000;
    f.T_W_C = SE3(Quat::Identity(), Vec3(shift * z / fx, 0, 0));
    f.left = tex(cv::Rect(margin + shift, 0, w, h)).clone();
    f.right = tex(cv::Rect(margin + shift + 20, 0, w, h)).clone();
    f.image = ImageFromMat(f.left);
    f.held_out = i == 2 || i == 5;
    frames.push_back(f);
  }
  return frames;
}

MapBuildOptions SmallOptions(int iterations) {
  MapBuildOptions o;
  o.seed.num_disparities = 32;
  o.seed.grid_step = 2;
  o.train.iterations = iterations;
  o.train.densify_from = iterations / 2;
  o.train.densify_until = iterations;
  o.train.densify_every = std::max(1, iterations / 2);
  return o;
}

TEST(MapBuilder, HeldOutViewsOfAStereoPlaneAreReconstructed) {
  const MapBuildResult r = BuildMap(StereoPlaneFrames(), kPinhole, kBaseline, SmallOptions(100));
  EXPECT_GT(r.seeded, 500u);
  EXPECT_EQ(r.held_out.frames, 2);
  // Measured: 25.6 dB from the seeds alone, 31.3 dB after 100 iterations.
  EXPECT_GT(r.held_out.psnr, 28.0);
  EXPECT_GT(r.held_out.ssim, 0.8);
  EXPECT_GT(r.training.psnr, 25.0);
}

// A loop correction that moves every keyframe by one rigid motion: the map moved with its
// keyframes renders the held-out frames at their corrected poses as well as before at the old
// ones; the unmoved map at the corrected poses does not.
TEST(MapBuilder, LoopCorrectionMovesTheSplatsWithTheirKeyframes) {
  std::vector<MapFrame> frames = StereoPlaneFrames();
  const MapBuildOptions o = SmallOptions(30);
  MapBuildResult r = BuildMap(frames, kPinhole, kBaseline, o);
  const SE3 D(Quat(Eigen::AngleAxisd(0.2, Vec3(0.3, 1, 0).normalized())), Vec3(0.3, -0.1, 0.2));
  std::vector<SE3> corrected;
  std::vector<int> held_out;
  for (size_t i = 0; i < frames.size(); ++i) {
    corrected.push_back(D * frames[i].T_W_C);
    if (frames[i].held_out) held_out.push_back(static_cast<int>(i));
  }
  const GaussianSet unmoved = r.set;
  const LoopCorrectionResult lc = CorrectForLoop(corrected, held_out, 10, kPinhole, o, &frames, &r);
  EXPECT_EQ(lc.moved, unmoved.size());
  EXPECT_EQ(lc.before.frames, 2);
  EXPECT_NEAR(lc.deformed.psnr, lc.before.psnr, 1e-6);
  EXPECT_GT(lc.refined.psnr, lc.deformed.psnr - 0.5);
  EXPECT_EQ(frames[2].T_W_C.t(), corrected[2].t());
  const ImageMetrics stale = Evaluate(unmoved, frames, held_out, kPinhole, r.exposure_times, r.exposures, o);
  EXPECT_LT(stale.psnr, lc.before.psnr - 5.0);
  EXPECT_THROW(CorrectForLoop({}, held_out, 0, kPinhole, o, &frames, &r), Error);
}

// Poses that drift away from the images (as VIO poses do): the keyframes seed and train at
// their drifted poses, pose refinement pulls them back towards one consistent map, and the
// held-out frames score better at the interpolated and fitted poses than at the drifted ones.
TEST(MapBuilder, PoseRefinementRecoversHeldOutFramesUnderDriftingPoses) {
  std::vector<MapFrame> frames = StereoPlaneFrames();
  for (size_t i = 0; i < frames.size(); ++i) {  // 1 px of image motion per 5 mm: 0.3 px more a frame
    const double drift = 0.0015 * (double(i) - 6);
    frames[i].T_W_C = SE3(Quat(Eigen::AngleAxisd(0.5 * drift, Vec3::UnitZ())), Vec3(0, drift, 0)) * frames[i].T_W_C;
  }
  MapBuildOptions o = SmallOptions(100);
  o.train.pose.enabled = true;
  o.train.pose.start_iteration = 20;
  o.train.pose.lr_translation = 1e-3;  // the plane is 0.5 m away: 1 px is 5 mm
  o.train.pose.lr_rotation = 1e-3;
  o.held_out_pose_iterations = 30;
  const MapBuildResult r = BuildMap(frames, kPinhole, kBaseline, o);
  EXPECT_EQ(r.held_out_poses, "fitted");
  EXPECT_EQ(r.held_out.psnr, r.held_out_fitted.psnr);
  // Measured: 28.37 dB at the drifted poses, 28.99 interpolated, 29.58 fitted.
  EXPECT_GT(r.held_out_interpolated.psnr, r.held_out_vio.psnr + 0.3) << "VIO " << r.held_out_vio.psnr << " dB";
  EXPECT_GT(r.held_out_fitted.psnr, r.held_out_vio.psnr + 0.8) << "VIO " << r.held_out_vio.psnr << " dB";
  ASSERT_EQ(r.frame_T_W_C.size(), frames.size());
  EXPECT_EQ(r.correction_m.size(), frames.size() - 2);
}


// After pose refinement the map's keyframe poses are the refined ones; a loop correction that
// puts the keyframes at better (here the true) poses replaces the refinement's correction rather
// than adding to it: the keyframes end at the corrected poses (refine_iterations 0), the held-out
// frames move with them, the map moved with its keyframes renders the held-out frames as well as
// before, and a short refinement from the corrected poses (pose refinement on) keeps them there.
TEST(MapBuilder, LoopCorrectionAfterPoseRefinementMovesTheRefinedMapToTheCorrectedPoses) {
  const std::vector<MapFrame> truth = StereoPlaneFrames();
  std::vector<MapFrame> frames = truth;
  for (size_t i = 0; i < frames.size(); ++i) {  // drifting poses, as in the test above
    const double drift = 0.0015 * (double(i) - 6);
    frames[i].T_W_C = SE3(Quat(Eigen::AngleAxisd(0.5 * drift, Vec3::UnitZ())), Vec3(0, drift, 0)) * frames[i].T_W_C;
  }
  MapBuildOptions o = SmallOptions(100);
  o.train.pose.enabled = true;
  o.train.pose.start_iteration = 20;
  o.train.pose.lr_translation = 1e-3;
  o.train.pose.lr_rotation = 1e-3;
  MapBuildResult r = BuildMap(frames, kPinhole, kBaseline, o);
  std::vector<SE3> drifted;
  for (size_t i = 0; i < frames.size(); ++i) {
    drifted.push_back(frames[i].T_W_C);
    frames[i].T_W_C = r.frame_T_W_C[i];  // the map's poses
  }
  std::vector<SE3> corrected;
  std::vector<int> held_out;
  for (size_t i = 0; i < frames.size(); ++i) {
    corrected.push_back(truth[i].T_W_C);
    if (frames[i].held_out) held_out.push_back(static_cast<int>(i));
  }
  std::vector<MapFrame> moved_frames = frames;
  MapBuildResult moved = r;
  const LoopCorrectionResult at_once = CorrectForLoop(corrected, held_out, 0, kPinhole, o, &moved_frames, &moved);
  for (size_t i = 0; i < frames.size(); ++i)
    if (!frames[i].held_out) {
      EXPECT_EQ((moved_frames[i].T_W_C.t() - corrected[i].t()).norm(), 0.0) << "keyframe " << i;
    }
  for (int i : held_out)  // between keyframes that moved to the truth: within 1 mm of it
    EXPECT_LT((moved_frames[i].T_W_C.t() - truth[i].T_W_C.t()).norm(), 1e-3) << "held-out frame " << i;
  EXPECT_GT(at_once.deformed.psnr, at_once.before.psnr - 0.5);
  // Adding the loop correction (truth_i drifted_i^-1) to the refined poses counts the drift twice.
  // Measured: before 28.99 dB, moved 28.57, counted twice 27.43; 34.68 after 30 more iterations.
  std::vector<MapFrame> twice_frames = frames;
  MapBuildResult twice = r;
  std::vector<SE3> twice_poses;
  for (size_t i = 0; i < frames.size(); ++i)
    twice_poses.push_back(truth[i].T_W_C * drifted[i].Inverse() * frames[i].T_W_C);
  const LoopCorrectionResult counted_twice =
      CorrectForLoop(twice_poses, held_out, 0, kPinhole, o, &twice_frames, &twice);
  EXPECT_LT(counted_twice.deformed.psnr, at_once.deformed.psnr - 0.5)
      << "twice " << counted_twice.deformed.psnr << ", once " << at_once.deformed.psnr << ", before "
      << at_once.before.psnr;

  const LoopCorrectionResult lc = CorrectForLoop(corrected, held_out, 30, kPinhole, o, &frames, &r);
  EXPECT_NEAR(lc.deformed.psnr, at_once.deformed.psnr, 1e-9);
  EXPECT_GT(lc.refined.psnr, lc.before.psnr - 0.3) << "before " << lc.before.psnr << ", moved " << lc.deformed.psnr;
  for (size_t i = 0; i < frames.size(); ++i)  // the prior holds the refined poses near the corrected ones
    EXPECT_LT((frames[i].T_W_C.t() - truth[i].T_W_C.t()).norm(), 5e-3) << "frame " << i;
  EXPECT_EQ(r.frame_T_W_C[held_out[0]].t(), frames[held_out[0]].T_W_C.t());
}

// A loop correction that disagrees between keyframes that see the same surface (the first six
// frames move by +8 mm across the view, the later ones by -8 mm: 1.6 px each way at 0.5 m, as
// refined and loop-corrected poses differ by a few non-rigid mm): a held-out frame of the second
// group moves with its neighbours but half of what it sees was seeded by the first group, so
// moving each splat with its seeding keyframe misaligns it by 3.2 px there; blending the
// corrections of the keyframes that see each splat (and moving each keyframe with what it sees)
// keeps the map aligned with the frames.
TEST(MapBuilder, LoopCorrectionThatDisagreesBetweenOverlappingKeyframesStaysAlignedWithTheObserversRule) {
  std::vector<MapFrame> frames = StereoPlaneFrames();
  frames[5].held_out = false;
  frames[8].held_out = true;  // shifted 48 px from frame 0: half its view was seeded by frames 0-4
  MapBuildOptions o = SmallOptions(60);
  MapBuildResult r = BuildMap(frames, kPinhole, kBaseline, o);
  std::vector<SE3> corrected;
  for (size_t i = 0; i < frames.size(); ++i)
    corrected.push_back(SE3(Quat::Identity(), Vec3(0, i < 6 ? 0.008 : -0.008, 0)) * frames[i].T_W_C);
  const std::vector<int> evaluate = {8};
  std::vector<MapFrame> seed_frames = frames;
  MapBuildResult seed_map = r;
  const LoopCorrectionResult seed = CorrectForLoop(corrected, evaluate, 0, kPinhole, o, &seed_frames, &seed_map);
  MapBuildOptions blend = o;
  blend.loop_deformation = LoopDeformation::kObservers;
  const LoopCorrectionResult observers = CorrectForLoop(corrected, evaluate, 0, kPinhole, blend, &frames, &r);
  EXPECT_EQ(observers.moved, seed.moved);
  // Measured: 29.88 dB before, 19.22 with the seeding rule, 26.34 with the observers rule (its
  // smooth deformation of the plane is not one rigid motion of the frame's view).
  EXPECT_GT(observers.deformed.psnr, seed.deformed.psnr + 5.0)
      << "before " << seed.before.psnr << ", seeding keyframe " << seed.deformed.psnr << ", observers "
      << observers.deformed.psnr;
  EXPECT_GT(observers.deformed.psnr, observers.before.psnr - 4.5);
  EXPECT_LT((frames[3].T_W_C.t() - corrected[3].t()).norm(), 0.008);  // near the correction, not at it
}

}  // namespace
}  // namespace dkvins::map
