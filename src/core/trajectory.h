// Stamped pose sequences: estimates and ground truth (body/IMU frame in the world).
#pragma once
#include <vector>

#include "core/lie.h"
#include "core/time.h"

namespace dkvins {

struct StampedPose {
  Timestamp t = 0;
  SE3 T_W_B;
};
using Trajectory = std::vector<StampedPose>;

}  // namespace dkvins
