#include "map/loop_deformation.h"

#include "core/error.h"

namespace dkvins::map {

size_t DeformWithKeyframes(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses, GaussianSet* set) {
  if (old_poses.size() != new_poses.size())
    throw Error("map loop deformation: " + std::to_string(old_poses.size()) + " old keyframe poses but " +
                std::to_string(new_poses.size()) + " new ones");
  std::vector<SE3> delta(old_poses.size());
  for (size_t k = 0; k < old_poses.size(); ++k) delta[k] = new_poses[k] * old_poses[k].Inverse();
  size_t moved = 0;
  for (Gaussian& g : set->gaussians) {
    if (g.seed_keyframe < 0 || g.seed_keyframe >= static_cast<int>(delta.size())) continue;
    const SE3& D = delta[g.seed_keyframe];
    g.set_mean(D * g.mean());
    g.set_rotation(D.so3() * g.rotation());
    ++moved;
  }
  return moved;
}

}  // namespace dkvins::map
