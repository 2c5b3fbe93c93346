// Offline map building from a finished run's keyframes: seed from each training keyframe's
// stereo pair in time order (where the map built so far does not explain it), then optimize
// over all training keyframes, then evaluate on held-out frames that were never trained on.
// Each training keyframe has its own exposure slot; a held-out frame uses the exposure of the
// training keyframe nearest in time (it has no image to fit one to without training on it).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/time.h"
#include "map/gaussian_set.h"
#include "map/loop_deformation.h"
#include "map/seeding.h"
#include "map/trainer.h"

namespace dkvins::map {

struct MapFrame {
  Timestamp t = 0;
  SE3 T_W_C;            // rectified left camera in the world
  Image image;          // rectified left image in [0, 1]
  cv::Mat left, right;  // rectified 8-bit pair (seeding; right may be empty for held-out frames)
  bool held_out = false;
};

// How the splats follow a loop correction (loop_deformation.h).
enum class LoopDeformation { kSeedKeyframe, kObservers };

struct MapBuildOptions {
  SeedOptions seed;
  TrainOptions train;
  double min_scene_extent = 1.0;  // m: lower bound of the extent for near-static sequences
  int sh_degree = 0;  // view-dependent colour: SH degree 0..3 (spherical_harmonics.h)
  // With train.pose.enabled: test-time pose fit steps per held-out frame (view_pose_fit.h), from
  // the pose interpolated between the refined keyframes; 0: the interpolated pose is scored.
  int held_out_pose_iterations = 0;
  LoopDeformation loop_deformation = LoopDeformation::kSeedKeyframe;  // CorrectForLoop
  int loop_blend_rounds = 1;  // the observers rule's smoothing rounds (loop_deformation.h)
  std::string Check() const;
};

struct ImageMetrics {
  int frames = 0;
  double psnr = 0, ssim = 0;      // means over the frames
  std::vector<double> frame_psnr;  // per frame, in the order evaluated
};

struct MapBuildResult {
  GaussianSet set;
  size_t seeded = 0;
  DensifyResult densify;
  double scene_extent = 0;
  double final_loss = 0;  // mean photometric loss of the last 100 iterations
  // held_out: at the poses named by held_out_poses ("vio", "interpolated" or "fitted"); with pose
  // refinement, the held-out figures at each of those that was computed.
  ImageMetrics held_out, training;
  std::string held_out_poses = "vio";
  ImageMetrics held_out_vio, held_out_interpolated, held_out_fitted;
  // Per frame: the pose the map was trained (refined keyframes) or scored (held-out) at, T_W_C.
  std::vector<SE3> frame_T_W_C;
  // Per training keyframe: |translation| and angle of its refinement T_W_C_vio^-1 frame_T_W_C.
  std::vector<double> correction_m, correction_deg;
  double seed_seconds = 0, train_seconds = 0;
  std::vector<Timestamp> exposure_times;  // per training keyframe (its exposure slot), time order
  std::vector<Exposure> exposures;
};

View MakeView(const Pinhole& pinhole, const SE3& T_W_C);

// Seeds f (stereo pair needed) where the set does not yet explain it; returns how many were added.
// The new Gaussians carry seed_keyframe = keyframe.
size_t SeedKeyframe(const MapFrame& f, const Pinhole& pinhole, double baseline, int keyframe,
                    const MapBuildOptions& options, GaussianSet* set);

// Pinhole of the frames (all the same). `log` gets progress lines.
MapBuildResult BuildMap(const std::vector<MapFrame>& frames, const Pinhole& pinhole, double baseline,
                        const MapBuildOptions& options, const std::function<void(const std::string&)>& log = {});

// Metrics of the set rendered at the given frames (exposure: nearest training frame's), at the
// frames' own poses or at T_W_C[i] for frame i.
ImageMetrics Evaluate(const GaussianSet& set, const std::vector<MapFrame>& frames, const std::vector<int>& which,
                      const Pinhole& pinhole, const std::vector<Timestamp>& exposure_times,
                      const std::vector<Exposure>& exposures, const MapBuildOptions& options,
                      const std::vector<SE3>* T_W_C = nullptr);

// Held-out frames (indices into frames) on the revisited part of the trajectory: the camera is
// within 0.5 m of where it was (any frame of `frames`) at least 10 s earlier.
std::vector<int> RevisitedHeldOut(const std::vector<MapFrame>& frames);

// Loop closure after the map was built (VIGS-SLAM's deformation): the training keyframes move
// from their poses in `frames` (the map's poses: VIO, or refined) to `corrected[i]` (T_W_C;
// only the training keyframes' entries are used) and the Gaussians with them by
// options.loop_deformation (loop_deformation.h: with their seeding keyframe, the keyframes
// ending at the corrected poses; or by the blend of their observers', the keyframes moving with
// what they see); each held-out frame moves with the keyframes' world-frame correction
// interpolated in time; then `refine_iterations` steps of training at the new poses
// (no densification; with options.train.pose enabled the keyframe poses are refined again from
// the corrected ones, and the held-out frames follow). `frames` and map->frame_T_W_C end at the
// final poses.
struct LoopCorrectionResult {
  size_t moved = 0;
  ImageMetrics before, deformed, refined;  // on `evaluate`, at the old poses / new poses / new poses
  double seconds = 0;
};
LoopCorrectionResult CorrectForLoop(const std::vector<SE3>& corrected, const std::vector<int>& evaluate,
                                    int refine_iterations, const Pinhole& pinhole, const MapBuildOptions& options,
                                    std::vector<MapFrame>* frames, MapBuildResult* map);

}  // namespace dkvins::map
