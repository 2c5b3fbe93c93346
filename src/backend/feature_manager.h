// Feature tracks inside the sliding window: observations per window frame, anchor frame,
// inverse depth, and the bookkeeping when the window slides.
#pragma once
#include <cstdint>
#include <map>
#include <vector>

#include "core/feature_frame.h"
#include "core/lie.h"

namespace dkvins::backend {

// A window frame's key: given when the frame enters the window and never changed, so that a frame
// leaving the window renumbers no observation (issue 14). Later frames have larger keys.
using FrameKey = int64_t;

struct FeatureObservation {
  FrameKey key = 0;  // the observing window frame's
  Vec2 xy0 = Vec2::Zero();
  bool has_right = false;
  Vec2 xy1 = Vec2::Zero();
  Vec2 vel0 = Vec2::Zero(), vel1 = Vec2::Zero();  // image-plane velocities (per s), FeatureFrame's
  double row0 = 0.0, row1 = 0.0;  // raw pixel rows (v of uv0, uv1): exposure time of a rolling shutter
};

struct FeatureTrack {
  FeatureId id = 0;
  std::vector<FeatureObservation> obs;  // increasing key; obs.front() is the anchor
  double inv_depth = -1.0;              // in the anchor's left camera; <= 0: unknown
  int outlier_count = 0;
  FrameKey anchor_key() const { return obs.front().key; }
  bool HasDepth() const { return inv_depth > 0.0; }
};

// World-frame poses of the left and right camera of each window frame, in window order.
struct CameraPoses {
  std::vector<FrameKey> keys;  // increasing
  std::vector<SE3> T_W_C0, T_W_C1;
  void Add(FrameKey key, const SE3& T_W_C0_k, const SE3& T_W_C1_k);
  // The poses of the frame with that key; throws dkvins::Error for a key not in the window.
  const SE3& C0(FrameKey key) const { return T_W_C0[Index(key)]; }
  const SE3& C1(FrameKey key) const { return T_W_C1[Index(key)]; }
  size_t Index(FrameKey key) const;
};

class FeatureManager {
 public:
  // Adds a frame's observations under `key` (larger than every key added before). Returns the
  // number of features that already had a track (tracked, not new).
  int AddFrame(FrameKey key, const FeatureFrame& ff);

  // Mean parallax (normalized units) between frames a and b over features seen in both,
  // and how many such features there are.
  double MeanParallax(FrameKey a, FrameKey b, int* count) const;
  // The same with the rotation between the frames taken out: a's rays are rotated into b's
  // left camera by R_Cb_Ca before projecting, so only translation (which triangulates) counts.
  double MeanParallax(FrameKey a, FrameKey b, const Mat3& R_Cb_Ca, int* count) const;
  // Median of the same per-feature parallaxes (robust to a few bad tracks).
  double MedianParallax(FrameKey a, FrameKey b, int* count) const;

  // Triangulates features without depth from all their left (and right) observations.
  // Accepts a depth only if the rays subtend enough angle (min_angle_rad) and it lies
  // in [min_depth, max_depth] in every observing camera.
  int Triangulate(const CameraPoses& cams, double min_angle_rad, double min_depth, double max_depth);

  // Drops all observations of the frame `key` (the other frames' keep theirs). Depths whose
  // anchor changes are carried to the new anchor through the poses, which still hold that frame.
  void RemoveFrame(FrameKey key, const CameraPoses& cams_before);

  void RemoveTrack(FeatureId id) { tracks_.erase(id); }
  void Clear() { tracks_.clear(); }

  std::map<FeatureId, FeatureTrack>& tracks() { return tracks_; }
  const std::map<FeatureId, FeatureTrack>& tracks() const { return tracks_; }

  // 3D point in the world from the anchor's depth.
  static Vec3 PointInWorld(const FeatureTrack& t, const CameraPoses& cams);

 private:
  std::map<FeatureId, FeatureTrack> tracks_;
};

}  // namespace dkvins::backend
