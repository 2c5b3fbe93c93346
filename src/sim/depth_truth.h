// Ground-truth depth of the simulated room seen by a pinhole camera (for the dense map's depth
// error, issue 21): z in the camera frame of the first surface hit through each pixel centre.
#pragma once
#include <vector>

#include "core/lie.h"
#include "sim/scene.h"

namespace dkvins::sim {

struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

// Row-major width * height depths in m (0 where the ray hits nothing). T_W_C: camera in the
// scene's world frame (the simulator's ground-truth frame).
std::vector<double> TrueDepth(const Scene& scene, const PinholeIntrinsics& k, const SE3& T_W_C);

}  // namespace dkvins::sim
