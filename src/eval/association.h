// Time association of an estimate with a ground truth, as evo's nearest-timestamp sync does.
#pragma once
#include <vector>

#include "core/trajectory.h"

namespace dkvins::eval {

// Index pairs (est_index[k], gt_index[k]) of associated poses, in the order of the iterated
// trajectory.
struct Association {
  std::vector<int> est_index;
  std::vector<int> gt_index;
  int size() const { return static_cast<int>(est_index.size()); }
};

// Nearest-timestamp association with |dt| <= max_diff_s (evo `--t_max_diff`, default 0.01 s).
// Like evo's associate_trajectories: the trajectory with fewer poses is iterated (the
// estimate when both have the same length); each of its poses is paired with the pose of the
// other trajectory whose stamp is nearest (the first one on a tie). Poses of the iterated
// trajectory are never dropped except for the |dt| limit, so duplicated stamps give one pair
// each (possibly sharing the partner) and a pose of the longer trajectory can be used twice.
// Works for unsorted input (brute force is avoided only when the searched side is sorted).
// Throws DataError when nothing associates.
Association Associate(const Trajectory& est, const Trajectory& gt, double max_diff_s = 0.01);

// Picks the associated poses: out_est[k] = est[a.est_index[k]], out_gt[k] = gt[a.gt_index[k]].
void SelectAssociated(const Trajectory& est, const Trajectory& gt, const Association& a, Trajectory* out_est,
                      Trajectory* out_gt);

}  // namespace dkvins::eval
