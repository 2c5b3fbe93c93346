// Keeping the map consistent after loop closure (as VIGS-SLAM does): when the pose graph moves
// keyframe k from T_W_Ck(old) to T_W_Ck(new), the Gaussians move with it,
// mean' = D mean and R' = R_D R with D_k = T_W_Ck(new) T_W_Ck(old)^-1 (scales unchanged).
// Two rules for which D a Gaussian takes:
//  * seeding keyframe (DeformWithKeyframes): D of the keyframe that seeded it. Exact when the
//    corrections agree where keyframes see the same surface; where two keyframes that see one
//    surface (a first visit and a revisit) get corrections that differ by a few mm, the
//    surface's splats from the two move apart and the map tears along their seams.
//  * observers (DeformWithObservers): the blend of the D of every keyframe that sees it,
//    weighted by how much it contributes to that keyframe's image, so overlapping splats move
//    together; each keyframe then moves by the blend of its splats' corrections (what it sees
//    moved by), not by its own D_k, so it stays aligned with its part of the map. The
//    keyframes end near, not at, the new poses (within the disagreement between the D_k).
// Blends are weighted means of the corrections' se(3) logarithms (they are a few cm / mrad).
// Gaussians without a seeding keyframe (seed_keyframe < 0 or out of range) and, for the
// observers rule, not seen by any keyframe keep the seeding rule's motion (or stay).
#pragma once
#include <utility>
#include <vector>

#include "core/lie.h"
#include "map/gaussian_set.h"
#include "map/raster_options.h"
#include "map/view.h"

namespace dkvins::map {

// old_poses[k], new_poses[k]: keyframe k's camera pose T_W_C before and after the correction.
// Returns how many Gaussians moved. Throws Error when the two lists differ in length.
size_t DeformWithKeyframes(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses, GaussianSet* set);

// Per view: (Gaussian index, sum over pixels of its blending weight a_i T_i) for the Gaussians
// it renders with weight > 0, in index order. (The colour gradient of a render for dL/dC = 1.)
using Contributions = std::vector<std::vector<std::pair<int, float>>>;
Contributions ContributionWeights(const GaussianSet& set, const std::vector<View>& views, const RasterOptions& options);

struct ObserverDeformation {
  size_t moved = 0;
  std::vector<SE3> keyframe_poses;  // new T_W_C per keyframe: (blend of its splats' D) old pose
};
// The observers rule; old_poses[k] is where keyframe k saw the set (`contributions` from views
// at old_poses, same order). rounds > 1 smooths further: each splat takes the blend of its
// observers' (blended) keyframe corrections, and the keyframes the blend of those, rounds - 1
// more times. Throws Error on mismatched lengths or rounds < 1.
ObserverDeformation DeformWithObservers(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses,
                                        const Contributions& contributions, GaussianSet* set, int rounds = 1);

}  // namespace dkvins::map
