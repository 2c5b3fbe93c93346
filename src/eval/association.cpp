#include "eval/association.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::eval {
namespace {

bool IsSorted(const Trajectory& t) {
  return std::is_sorted(t.begin(), t.end(), [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
}

// Index of the pose of `traj` nearest in time to `t`; the lowest index on ties (numpy argmin).
int Nearest(const Trajectory& traj, bool sorted, Timestamp t) {
  auto dist = [&](size_t i) {
    const Timestamp d = traj[i].t - t;
    return d < 0 ? -d : d;
  };
  if (!sorted) {
    size_t best = 0;
    for (size_t i = 1; i < traj.size(); ++i)
      if (dist(i) < dist(best)) best = i;
    return static_cast<int>(best);
  }
  // First pose with stamp >= t; the nearest is it or its predecessor. Among equal stamps the
  // first occurrence is the lowest index, which lower_bound already gives.
  auto it = std::lower_bound(traj.begin(), traj.end(), t, [](const StampedPose& p, Timestamp v) { return p.t < v; });
  size_t hi = static_cast<size_t>(it - traj.begin());
  if (hi == traj.size()) --hi;
  if (hi == 0) return 0;
  size_t lo = hi - 1;
  // Walk back to the first pose with the predecessor's stamp (duplicates).
  while (lo > 0 && traj[lo - 1].t == traj[lo].t) --lo;
  return static_cast<int>(dist(lo) <= dist(hi) ? lo : hi);
}

}  // namespace

Association Associate(const Trajectory& est, const Trajectory& gt, double max_diff_s) {
  Association a;
  if (est.empty() || gt.empty()) throw DataError("association: empty trajectory");
  const Timestamp max_diff = static_cast<Timestamp>(std::llround(max_diff_s * 1e9));
  const bool iterate_gt = est.size() > gt.size();  // evo: iterate the shorter (the estimate on a tie)
  const Trajectory& shorter = iterate_gt ? gt : est;
  const Trajectory& longer = iterate_gt ? est : gt;
  const bool sorted = IsSorted(longer);
  for (size_t i = 0; i < shorter.size(); ++i) {
    const int j = Nearest(longer, sorted, shorter[i].t);
    const Timestamp d = std::llabs(longer[static_cast<size_t>(j)].t - shorter[i].t);
    if (d > max_diff) continue;
    a.est_index.push_back(iterate_gt ? j : static_cast<int>(i));
    a.gt_index.push_back(iterate_gt ? static_cast<int>(i) : j);
  }
  if (a.est_index.empty())
    throw DataError(fmt::format("association: no estimate stamp within {} s of a ground-truth stamp "
                                "(estimate {:.3f}..{:.3f} s, ground truth {:.3f}..{:.3f} s)",
                                max_diff_s, ToSeconds(est.front().t), ToSeconds(est.back().t),
                                ToSeconds(gt.front().t), ToSeconds(gt.back().t)));
  return a;
}

void SelectAssociated(const Trajectory& est, const Trajectory& gt, const Association& a, Trajectory* out_est,
                      Trajectory* out_gt) {
  out_est->clear();
  out_gt->clear();
  for (int k = 0; k < a.size(); ++k) {
    out_est->push_back(est[static_cast<size_t>(a.est_index[static_cast<size_t>(k)])]);
    out_gt->push_back(gt[static_cast<size_t>(a.gt_index[static_cast<size_t>(k)])]);
  }
}

}  // namespace dkvins::eval
