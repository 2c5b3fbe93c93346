// Tracked observations of one (stereo) image frame: what any front-end hands the back-end.
#pragma once
#include <cstdint>
#include <vector>

#include "core/time.h"
#include "core/types.h"

namespace dkvins {

using FeatureId = std::uint64_t;

struct TrackedFeature {
  FeatureId id = 0;        // stable across frames for one physical point
  Vec2 uv0 = Vec2::Zero();  // left (cam0) pixel, raw (distorted) image
  Vec2 xy0 = Vec2::Zero();  // left normalized undistorted coordinates (x/z, y/z)
  bool has_right = false;
  Vec2 uv1 = Vec2::Zero();  // right (cam1) pixel
  Vec2 xy1 = Vec2::Zero();  // right normalized undistorted coordinates
  int track_length = 1;     // number of frames this id has been seen in, this one included
  // Image-plane velocity of the track in normalized coordinates per second (left, right), from
  // its position in the previous frame (frontend/feature_velocity.h); zero on a track's first
  // frame. Used by the online camera-IMU time offset (backend, Qin & Shen 2018).
  Vec2 vel0 = Vec2::Zero();
  Vec2 vel1 = Vec2::Zero();
};

// Where a front-end's time went on one frame, ms (the matching front-ends fill it; KLT leaves 0).
struct FrontendTiming {
  double extract_ms = 0.0;   // detection + description (the network's inference), left and right
  double match_ms = 0.0;     // descriptor matching, temporal and stereo
  double geometry_ms = 0.0;  // the rest: gates, RANSAC, epipolar checks, LK refinement and following
};

struct FeatureFrame {
  Timestamp t = 0;
  std::vector<TrackedFeature> features;
  // Front-end bookkeeping for stats (not used by the estimator).
  int num_new = 0;
  int num_rejected_ransac = 0;
  int num_rejected_epipolar = 0;
  FrontendTiming timing;
};

}  // namespace dkvins
