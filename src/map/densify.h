// Adaptive density control (Kerbl et al. 2023, Sec. 5.2): Gaussians whose average view-space
// (NDC) mean gradient exceeds a threshold are cloned when small (under-reconstruction) or split
// into two samples of themselves with scales / 1.6 when large (over-reconstruction); Gaussians
// that are almost transparent or too large in the world are removed.
#pragma once
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "map/adam.h"
#include "map/gaussian_set.h"

namespace dkvins::map {

struct DensifyOptions {
  double grad_threshold = 8e-4;   // average |dL/d uv_ndc|; 3DGS uses 2e-4 at ~1.6 Mpx, where the
                                  // per-pixel mean loss gives ~4x smaller gradients than at 376x240
  double percent_dense = 0.01;    // clone when max scale <= this * scene extent, else split
  double split_factor = 1.6;
  double min_opacity = 0.005;     // prune below
  double max_scale = 0.1;         // prune when max scale > this * scene extent
  size_t max_gaussians = 250000;  // no growth beyond
  std::string Check() const;
};

// Per-Gaussian view-space gradient statistics between two densification steps.
struct DensifyStats {
  std::vector<double> grad_sum;
  std::vector<int> count;
  void Resize(size_t n) {
    grad_sum.assign(n, 0.0);
    count.assign(n, 0);
  }
  void Add(const std::vector<double>& uv_norm, const std::vector<bool>& visible);
};

struct DensifyResult {
  size_t cloned = 0, split = 0, pruned = 0;
};

// Edits *set and keeps *adam's state aligned with it; stats are reset.
DensifyResult DensifyAndPrune(const DensifyOptions& o, double scene_extent, std::mt19937_64* rng, DensifyStats* stats,
                              GaussianSet* set, GaussianAdam* adam);

}  // namespace dkvins::map
