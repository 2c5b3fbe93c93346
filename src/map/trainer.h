// Optimization of a Gaussian set against keyframe images (Kerbl et al. 2023, Sec. 5 and 7.1):
// each iteration renders one training view, applies its affine exposure (out = exp(a) C + b,
// one (a, b) per exposure slot: EuRoC's auto exposure), evaluates L1 + lambda D-SSIM plus an
// isotropy regularizer w * mean_i sum_j |s_ij - mean_j s_ij| on the scales (keeps splats from
// becoming needles), back-propagates and takes a sparse Adam step on the Gaussians it sees; every densify_every iterations
// within [densify_from, densify_until] it clones, splits and prunes (densify.h).
#pragma once
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "map/adam.h"
#include "map/densify.h"
#include "map/gaussian_set.h"
#include "map/image.h"
#include "map/photometric_loss.h"
#include "map/pose_refinement.h"
#include "map/raster_options.h"
#include "map/view.h"

namespace dkvins::map {

struct TrainingView {
  View view;
  Image target;
  int exposure = 0;  // exposure slot
};

struct Exposure {
  double log_gain = 0, bias = 0;
};
Image ApplyExposure(const Image& image, const Exposure& e);

struct TrainOptions {
  int iterations = 3000;
  // Learning rates; the mean's decays exponentially from init to final (times the scene extent).
  double lr_mean_init = 1.6e-4, lr_mean_final = 1.6e-6;
  // Colour and log scale 4x / 2x the 3DGS rates: ~1000 iterations here instead of 30k (measured on the
  // simulated 40 s sequence: held-out 18.4 dB instead of 17.6 dB).
  double lr_log_scale = 1e-2, lr_rotation = 1e-3, lr_opacity = 5e-2, lr_colour = 1e-2, lr_exposure = 1e-3;
  // SH bands >= 1 (when the set's sh_degree > 0): 3DGS's lr_rest = lr_dc / 20 (of this lr_colour),
  // and band l trains from iteration l * sh_band_every (3DGS: one band per 1000 of 30k; 0: all
  // bands from the start).
  double lr_sh_rest = 5e-4;
  int sh_band_every = 250;
  bool optimize_exposure = true;
  double isotropy_weight = 10.0;
  int densify_from = 200, densify_until = 2000, densify_every = 100;
  DensifyOptions densify;
  LossOptions loss;
  RasterOptions raster;
  PoseRefineOptions pose;  // per-view pose corrections (off by default)
  std::uint64_t seed = 1;
  std::string Check() const;  // "" when valid
};

// Isotropy regularizer over the Gaussians with active[i] (all when active is empty), its value
// and its gradient (added into grads' log-scale entries).
double IsotropyLoss(const GaussianSet& set, double weight, std::vector<GaussianGrad>* grads,
                    const std::vector<bool>& active = {});

// Photometric loss of exp(a) render + b against target and its gradients: dL/d render (image),
// dL/d a and dL/d b.
double ExposedLoss(const Image& render, const Exposure& e, const Image& target, const LossOptions& options,
                   Image* dL_drender, double* g_log_gain, double* g_bias);

struct TrainProgress {
  int iteration = 0;
  double loss = 0;
  size_t gaussians = 0;
};

class Trainer {
 public:
  // views must outlive the trainer; scene_extent (m) scales the mean learning rate and the
  // densification sizes (3DGS: radius of the camera centres' bounding sphere).
  Trainer(GaussianSet* set, const std::vector<TrainingView>* views, int num_exposures, double scene_extent,
          const TrainOptions& options);

  // One iteration on views[view]; returns the photometric loss.
  double Step(int view);
  // options.iterations iterations over views in a random order per epoch.
  void Train(const std::function<void(const TrainProgress&)>& progress = {});
  // Called by the owner after it adds Gaussians to the set (seeding).
  void SyncWithSet();
  // For a copy of this trainer: train copies of the set and views from this state on (the live
  // map's control run). Both must outlive the trainer and match the originals' sizes.
  void Rebind(GaussianSet* set, const std::vector<TrainingView>* views) {
    set_ = set;
    views_ = views;
  }

  const std::vector<Exposure>& exposures() const { return exposures_; }
  // Starts from earlier exposures (one per slot; throws Error on a count mismatch).
  void SetExposures(const std::vector<Exposure>& exposures);
  int iteration() const { return iteration_; }
  // views[view]'s pose as trained: its VIO pose, corrected when options.pose.enabled.
  SE3 TrainedPose(int view) const;
  DensifyResult densify_totals() const { return densify_totals_; }

 private:
  std::array<double, kNumParams> LearningRates() const;
  int ActiveShDegree() const;  // the bands trained at this iteration

  GaussianSet* set_;
  const std::vector<TrainingView>* views_;
  double extent_;
  TrainOptions o_;
  std::vector<Exposure> exposures_;
  GaussianAdam adam_;
  VectorAdam exposure_adam_;
  PoseCorrections poses_;
  DensifyStats stats_;
  DensifyResult densify_totals_;
  std::mt19937_64 rng_;
  int iteration_ = 0;
};

}  // namespace dkvins::map
