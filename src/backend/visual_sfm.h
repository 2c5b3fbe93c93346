// Vision-only structure from motion over a short window of frames, the first step of the
// dynamic monocular-inertial initialization (Qin et al., VINS-Mono, T-RO 2018, sec. V-A).
//
//  1. Reference frame l: the oldest frame with enough raw parallax and correspondences to the
//     newest frame N whose relative pose the essential matrix (5-point RANSAC) gives with enough
//     rotation-compensated parallax (rejects pure rotation).
//  2. Triangulate l-N, then PnP every other frame working outward from l (l+1 .. N-1, then
//     l-1 .. 0), triangulating newly visible features after each.
//  3. Bundle adjustment (Ceres, autodiff) with frame l fixed and the translation of N fixed
//     (the scale gauge), Huber loss on pixel-scaled residuals.
//
// Output frame: the camera frame of l ("c0"). Positions are up to scale: |p_c0_CN| = 1 before
// the bundle adjustment (fixed by it).
#pragma once
#include <map>
#include <string>
#include <vector>

#include "backend/feature_manager.h"
#include "core/feature_frame.h"
#include "core/lie.h"

namespace dkvins::backend {

// Observations of one frame: feature id -> left-camera normalized undistorted coords (x/z, y/z).
using FrameObservations = std::map<FeatureId, Vec2>;

struct SfmOptions {
  double focal_px = 460.0;              // converts normalized units to pixels for thresholds
  double min_parallax_px = 25.0;        // mean raw parallax between l and N
  int min_correspondences = 25;         // features seen in both l and N
  double min_rotation_compensated_parallax_px = 10.0;  // mean, over the essential inliers
  double ransac_threshold_px = 1.0;     // essential matrix RANSAC
  int min_essential_inliers = 20;
  double pnp_ransac_threshold_px = 3.0;
  int min_pnp_points = 12;
  double min_triangulation_angle_deg = 1.0;
  int ba_max_iterations = 50;
  double huber_px = 1.5;
  double max_rms_px = 2.0;              // after the bundle adjustment
  int min_points = 30;                  // triangulated points in the end

  std::string Check() const;  // "" when valid
};

struct SfmResult {
  bool ok = false;
  std::string reason;  // why it failed ("" when ok)
  int reference_frame = -1;  // l
  // Camera (left) of each input frame in the frame of camera l; positions up to scale.
  std::vector<SE3> T_c0_C;
  std::map<FeatureId, Vec3> points_c0;  // triangulated features in the frame of camera l
  double rms_px = 0.0;                  // reprojection RMS after the bundle adjustment
  int num_observations = 0;             // used in the bundle adjustment
};

// Runs the SfM on frames (oldest first). Needs at least 3 frames. Never throws on bad data:
// returns ok = false with a reason. Throws ConfigError when the options fail Check().
SfmResult SolveVisualSfm(const std::vector<FrameObservations>& frames, const SfmOptions& options = {});

// Input helpers.
FrameObservations ObservationsOf(const FeatureFrame& frame);
// Observations of the window frames with the keys `window` (in window order: element i of the
// result is frame window[i]) from the estimator's feature tracks.
std::vector<FrameObservations> ObservationsFromTracks(const FeatureManager& features,
                                                      const std::vector<FrameKey>& window);

// Mean parallax (normalized units) between two frames over common features, and their count.
double MeanParallax(const FrameObservations& a, const FrameObservations& b, int* count);

}  // namespace dkvins::backend
