// Keeping the map consistent after loop closure (as VIGS-SLAM does): when the pose graph moves
// keyframe k from T_W_Ck(old) to T_W_Ck(new), every Gaussian seeded by k moves rigidly with it,
// mean' = D_k mean and R' = R_Dk R with D_k = T_W_Ck(new) T_W_Ck(old)^-1 (scales unchanged).
// Gaussians without a seeding keyframe (seed_keyframe < 0 or out of range) stay where they are.
#pragma once
#include <vector>

#include "core/lie.h"
#include "map/gaussian_set.h"

namespace dkvins::map {

// old_poses[k], new_poses[k]: keyframe k's camera pose T_W_C before and after the correction.
// Returns how many Gaussians moved. Throws Error when the two lists differ in length.
size_t DeformWithKeyframes(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses, GaussianSet* set);

}  // namespace dkvins::map
