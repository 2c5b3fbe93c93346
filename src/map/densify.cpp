#include "map/densify.h"

#include <algorithm>

namespace dkvins::map {

std::string DensifyOptions::Check() const {
  if (!(grad_threshold > 0)) return "densify grad_threshold must be > 0";
  if (!(percent_dense > 0)) return "densify percent_dense must be > 0";
  if (!(split_factor > 1)) return "densify split_factor must be > 1";
  if (!(min_opacity >= 0 && min_opacity < 1)) return "densify min_opacity must be in [0, 1)";
  if (!(max_scale > 0)) return "densify max_scale must be > 0";
  return "";
}

void DensifyStats::Add(const std::vector<double>& uv_norm, const std::vector<bool>& visible) {
  for (size_t i = 0; i < uv_norm.size() && i < grad_sum.size(); ++i)
    if (visible[i]) {
      grad_sum[i] += uv_norm[i];
      ++count[i];
    }
}

namespace {

// A sample of g's own distribution as the mean of a smaller copy.
Gaussian SplitChild(const Gaussian& g, double factor, std::mt19937_64* rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const Vec3 s = g.scale();
  const Vec3 local(s.x() * n01(*rng), s.y() * n01(*rng), s.z() * n01(*rng));
  Gaussian c = g;
  c.set_mean(g.mean() + g.rotation() * local);
  for (int k = 0; k < 3; ++k) c.p[kLogScale + k] = g.p[kLogScale + k] - std::log(factor);
  return c;
}

}  // namespace

DensifyResult DensifyAndPrune(const DensifyOptions& o, double extent, std::mt19937_64* rng, DensifyStats* stats,
                              GaussianSet* set, GaussianAdam* adam) {
  DensifyResult res;
  const size_t n = set->size();
  std::vector<bool> keep(n, true);
  std::vector<Gaussian> added;
  for (size_t i = 0; i < n; ++i) {
    const Gaussian& g = set->gaussians[i];
    const bool grow = stats->count[i] > 0 && stats->grad_sum[i] / stats->count[i] >= o.grad_threshold;
    if (!grow || n + added.size() >= o.max_gaussians) continue;
    if (g.scale().maxCoeff() <= o.percent_dense * extent) {
      added.push_back(g);  // clone: the optimizer moves the copies apart
      ++res.cloned;
    } else {
      added.push_back(SplitChild(g, o.split_factor, rng));
      added.push_back(SplitChild(g, o.split_factor, rng));
      keep[i] = false;
      ++res.split;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const Gaussian& g = set->gaussians[i];
    if (keep[i] && (g.opacity() < o.min_opacity || g.scale().maxCoeff() > o.max_scale * extent)) {
      keep[i] = false;
      ++res.pruned;
    }
  }
  std::vector<Gaussian> kept;
  kept.reserve(n + added.size());
  for (size_t i = 0; i < n; ++i)
    if (keep[i]) kept.push_back(set->gaussians[i]);
  adam->Keep(keep);
  for (const Gaussian& g : added) {
    kept.push_back(g);
    adam->Append(0);
  }
  set->gaussians = std::move(kept);
  stats->Resize(set->size());
  return res;
}

}  // namespace dkvins::map
