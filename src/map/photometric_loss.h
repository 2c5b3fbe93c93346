// Photometric loss of a render against its keyframe image (Kerbl et al. 2023 eq. 7):
// L = (1 - lambda) L1 + lambda (1 - SSIM), and the metrics PSNR and SSIM.
// SSIM (Wang et al. 2004): 11x11 Gaussian window (sigma 1.5), zero padding, C1 = 0.01^2,
// C2 = 0.03^2 for images in [0, 1], averaged over pixels and channels. Its gradient: with
// mu = G*x, s_xx = G*(x^2) - mu_x^2, s_xy = G*(xy) - mu_x mu_y and S = A1 A2 / (B1 B2),
// d mean(S)/dx = (G^T*(dS/dmu_x - 2 mu_x dS/ds_xx - mu_y dS/ds_xy) + 2x G^T*(dS/ds_xx)
//                 + y G^T*(dS/ds_xy)) / N  (G is symmetric, so G^T* = G*).
#pragma once
#include <string>

#include "map/image.h"

namespace dkvins::map {

struct LossOptions {
  double lambda_dssim = 0.2;
  int ssim_window = 11;
  double ssim_sigma = 1.5;
  std::string Check() const;  // "" when valid
};

// Mean SSIM of a against b; *grad_a (optional) = d SSIM / d a.
double Ssim(const Image& a, const Image& b, const LossOptions& options, Image* grad_a = nullptr);
// Mean absolute difference; *grad_a (optional) = d L1 / d a.
double L1(const Image& a, const Image& b, Image* grad_a = nullptr);
// The training loss; *grad_rendered (optional) = dL / d rendered.
double PhotometricLoss(const Image& rendered, const Image& target, const LossOptions& options,
                       Image* grad_rendered = nullptr);
// 10 log10(1 / MSE), images in [0, 1] (rendered values are clamped to [0, 1] first).
double Psnr(const Image& rendered, const Image& target);

}  // namespace dkvins::map
