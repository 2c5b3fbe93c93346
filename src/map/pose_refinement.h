// Per-keyframe camera pose refinement inside the map's training, as 3DGS SLAM systems refine
// their keyframe poses photometrically (MonoGS, Matsuki et al. 2024, Sec. 3.3; Photo-SLAM):
// training view k renders at T_C_W = Exp(xi_k) T_C_W^vio, xi_k = (rho, phi) a left correction of
// its VIO pose (core/lie.h order), and Adam steps xi_k along the rasterizer's pose gradient
// (rasterizer.h; the left Jacobian of Exp at the small xi_k is taken as the identity) plus the
// gradient of a weak prior towards the VIO pose,
//   L_prior = 0.5 w (|rho|^2 / s_t^2 + |phi|^2 / s_r^2),
// which holds the gauge: moving every pose and the map together changes no image, only the prior.
#pragma once
#include <string>
#include <vector>

#include "core/lie.h"
#include "core/time.h"
#include "map/adam.h"

namespace dkvins::map {

struct PoseRefineOptions {
  bool enabled = false;
  // m and rad per Adam step (the step is ~lr while the gradient is steady); 3e-3 because a keyframe
  // gets only ~15 steps in a ~1500-iteration CPU build (measured on the first 12 s of the simulated
  // `easy` sequence, 400 iterations: held-out 22.28 dB interpolated with 3e-3, 21.94 with 1e-3).
  double lr_translation = 3e-3;
  double lr_rotation = 3e-3;
  double final_lr_fraction = 0.1;  // both decay exponentially to this fraction at the last iteration
  double prior_weight = 1e-3;    // w
  double prior_translation_m = 0.02, prior_rotation_rad = 0.01;  // s_t, s_r
  int start_iteration = 100;     // corrections start once the map has settled at the VIO poses
  std::string Check() const;     // "" when valid
};

class PoseCorrections {
 public:
  PoseCorrections(size_t views, const PoseRefineOptions& options);
  // The corrected pose Exp(xi_view) T_C_W.
  SE3 Corrected(size_t view, const SE3& T_C_W) const;
  // One Adam step on view's correction for the photometric gradient dL/dxi, the prior added;
  // progress in [0, 1] sets the decayed learning rate.
  void Step(size_t view, const Vec6& photometric_gradient, double progress);
  Vec6 correction(size_t view) const;
  size_t size() const { return xi_.size() / 6; }
  void Resize(size_t views);  // new views start uncorrected

 private:
  PoseRefineOptions o_;
  std::vector<double> xi_;  // 6 per view
  VectorAdam adam_;
};

// Pose correction of a frame between refined keyframes: world-frame corrections
// D_k = T_W_C_refined_k T_W_C_vio_k^-1 (VIO drift is smooth in the world frame) interpolated at t
// on the geodesic D_a Exp(s Log(D_a^-1 D_b)) between the keyframes before and after t (times
// ascending), the nearest one's outside them. Throws Error when the lists are empty or differ in size.
SE3 InterpolateWorldCorrection(const std::vector<Timestamp>& times, const std::vector<SE3>& corrections, Timestamp t);

}  // namespace dkvins::map
