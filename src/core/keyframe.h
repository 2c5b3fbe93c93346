// A keyframe as the estimators hand it on once its pose is final (to loop closure, the landmark
// map and the observers): the pose, the segment and its left-image features, with the world point
// where the feature's depth is estimated. One plain type on that arrow of the data flow, so that
// its consumers need no estimator header.
#pragma once
#include <vector>

#include "core/feature_frame.h"
#include "core/lie.h"
#include "core/time.h"

namespace dkvins {

struct KeyframeFeature {
  FeatureId id = 0;
  Vec2 uv0 = Vec2::Zero();  // raw left pixel
  Vec2 xy0 = Vec2::Zero();  // left normalized coordinates
  bool has_point = false;
  Vec3 p_W = Vec3::Zero();  // when has_point
};

struct KeyframeData {
  Timestamp t = 0;       // IMU clock (the pose's stamp)
  Timestamp t_cam = -1;  // camera stamp of its image (-1: the same as t)
  Timestamp CameraStamp() const { return t_cam >= 0 ? t_cam : t; }
  SE3 T_W_B;
  int segment = 0;  // number of estimator resets before this keyframe (a new segment after each)
  std::vector<KeyframeFeature> features;
};

}  // namespace dkvins
