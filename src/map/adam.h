// Adam (Kingma & Ba 2015) over the Gaussians' flat parameter vectors, one learning rate per
// parameter group (mean, log scale, rotation, opacity, colour), as 3DGS trains them.
#pragma once
#include <array>
#include <vector>

#include "map/gaussian_set.h"

namespace dkvins::map {

struct AdamOptions {
  double beta1 = 0.9, beta2 = 0.999, epsilon = 1e-15;
};

// SH bands >= 1 (set->sh_degree > 0): grads has set->RestStride() values per Gaussian; only the
// first `active` coefficients of each channel step (the active degree's), at rate lr.
struct AdamRestStep {
  const std::vector<double>* grads = nullptr;
  double lr = 0;
  int active = 0;
};

class GaussianAdam {
 public:
  explicit GaussianAdam(AdamOptions o = {}) : o_(o) {}
  // One step for every Gaussian with active[i] (sparse Adam: each Gaussian counts its own steps,
  // the others keep parameters and moments); lr[k] is parameter k's learning rate. Gradients
  // and the set must have the size of the optimizer's state (Resize/Keep after densification).
  void Step(const std::vector<GaussianGrad>& grads, const std::vector<bool>& active,
            const std::array<double, kNumParams>& lr, GaussianSet* set, const AdamRestStep& rest = {});
  // Values per Gaussian of the SH state (GaussianSet::RestStride); resets that state.
  void SetRestStride(size_t stride);
  void Resize(size_t n);                    // new entries start with zero moments
  void Keep(const std::vector<bool>& keep);  // drops the state of removed Gaussians
  void Append(size_t source);               // state for a copy of Gaussian `source` (zero moments)
  size_t size() const { return m_.size(); }
  size_t rest_stride() const { return rest_stride_; }

 private:
  AdamOptions o_;
  std::vector<GaussianGrad> m_, v_;
  size_t rest_stride_ = 0;
  std::vector<double> m_rest_, v_rest_;  // rest_stride_ per Gaussian
  std::vector<int> steps_;  // per Gaussian (bias correction restarts for new Gaussians)
};

// Adam for a small dense vector (exposure parameters).
class VectorAdam {
 public:
  explicit VectorAdam(size_t n, AdamOptions o = {}) : o_(o), m_(n, 0.0), v_(n, 0.0), steps_(n, 0) {}
  // Steps only the entries listed in `active` (the others keep their moments).
  void Step(const std::vector<size_t>& active, const std::vector<double>& grad, double lr, std::vector<double>* x);
  void Resize(size_t n);  // new entries start with zero moments

 private:
  AdamOptions o_;
  std::vector<double> m_, v_;
  std::vector<int> steps_;
};

}  // namespace dkvins::map
