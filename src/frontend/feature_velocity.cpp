#include "frontend/feature_velocity.h"

#include "core/time.h"

namespace dkvins::frontend {
namespace {

// (b - a) / (b.t - a.t) for the left and the right point; zero where undefined.
template <typename Seen>
void Difference(const Seen& a, const Seen& b, Vec2* v0, Vec2* v1) {
  v0->setZero();
  v1->setZero();
  if (b.t <= a.t) return;
  const double inv_dt = 1.0 / ToSeconds(b.t - a.t);
  *v0 = (b.xy0 - a.xy0) * inv_dt;
  if (a.has_right && b.has_right) *v1 = (b.xy1 - a.xy1) * inv_dt;
  if (!v0->allFinite()) v0->setZero();
  if (!v1->allFinite()) v1->setZero();
}

}  // namespace

void FeatureVelocity::Fill(FeatureFrame* frame) {
  if (frame->t <= t_prev_) history_.clear();
  std::unordered_map<FeatureId, History> next;
  next.reserve(frame->features.size());
  for (TrackedFeature& f : frame->features) {
    const Seen now{frame->t, f.xy0, f.xy1, f.has_right};
    History h;
    h.last = now;
    const auto it = history_.find(f.id);
    if (it == history_.end() || it->second.last.t != t_prev_) {
      f.vel0.setZero();  // new, or lost for a frame: no velocity yet
      f.vel1.setZero();
    } else {
      if (it->second.has_before) Difference(it->second.before, it->second.last, &f.vel0, &f.vel1);
      else Difference(it->second.last, now, &f.vel0, &f.vel1);  // only two positions so far
      h.before = it->second.last;
      h.has_before = true;
    }
    next[f.id] = h;
  }
  history_.swap(next);
  t_prev_ = frame->t;
}

}  // namespace dkvins::frontend
