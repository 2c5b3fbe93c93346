// Image-plane velocity of every tracked feature, in normalized coordinates per second, for the
// online camera-IMU time offset (backend/reprojection_factors.h, TimedObservation), left and
// right camera separately. The one place where FeatureFrame::vel0/vel1 are filled, for every
// front-end and for ready-made feature sources alike (pipeline/vio_runner.cpp calls it on each
// frame).
//
// The velocity given to frame k is the difference of the two frames BEFORE it,
//     vel_k = (xy_{k-1} - xy_{k-2}) / (t_{k-1} - t_{k-2}),
// not the backward difference (xy_k - xy_{k-1}) / dt: that one contains frame k's own position
// noise n_k, and the correction xy_k - (td - td_frame) vel_k then cancels part of n_k, which
// pulls the time offset towards +dt/2 on noisy tracks (25 ms at 20 Hz, measured on the
// feature-level simulation with 0.5 px noise). A track seen in only two frames gets the
// backward difference (there is nothing older); a new track gets zero.
#pragma once
#include <unordered_map>

#include "core/feature_frame.h"

namespace dkvins::frontend {

class FeatureVelocity {
 public:
  // Fills frame->features[i].vel0/vel1 (zero for new ids, and for a frame not after the
  // previous one, which also restarts the history).
  void Fill(FeatureFrame* frame);
  void Reset() { history_.clear(); }

 private:
  struct Seen {
    Timestamp t = 0;
    Vec2 xy0 = Vec2::Zero(), xy1 = Vec2::Zero();
    bool has_right = false;
  };
  struct History {
    Seen last, before;  // the track's two newest positions
    bool has_before = false;
  };
  Timestamp t_prev_ = 0;
  std::unordered_map<FeatureId, History> history_;
};

}  // namespace dkvins::frontend
