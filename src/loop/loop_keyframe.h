// A keyframe in the loop-closure database: odometry pose, binary descriptors at its corners,
// their normalized coordinates and, where the estimator had a depth, the 3D point in the
// keyframe's own body frame (so it stays valid when the pose graph moves the keyframe).
#pragma once
#include <cstdint>
#include <vector>

#include "core/lie.h"
#include "core/time.h"
#include "loop/binary_descriptor.h"
#include "loop/vocabulary.h"

namespace dkvins::loop {

struct LoopKeyframe {
  int id = 0;          // index in the closer (= pose-graph node)
  Timestamp t = 0;
  int segment = 0;     // odometry segment (-1: loaded map)
  SE3 T_W_B_odom;      // odometry pose
  std::vector<Vec2> uv;                // raw pixels, index-aligned with descriptors
  std::vector<Vec2> xy;                // normalized undistorted coordinates
  std::vector<std::uint8_t> has_point;
  std::vector<Vec3> p_B;               // 3D point in this keyframe's body frame
  DescriptorSet descriptors;
  BowVector bow;
  FeatureVector fv;
  int NumPoints() const {
    int n = 0;
    for (auto h : has_point) n += h;
    return n;
  }
};

}  // namespace dkvins::loop
