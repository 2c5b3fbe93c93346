#include "map/pose_refinement.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace dkvins::map {

std::string PoseRefineOptions::Check() const {
  if (!(lr_translation >= 0 && lr_rotation >= 0)) return "pose learning rates must be >= 0";
  if (!(final_lr_fraction > 0 && final_lr_fraction <= 1)) return "pose final_lr_fraction must be in (0, 1]";
  if (!(prior_weight >= 0)) return "pose prior_weight must be >= 0";
  if (!(prior_translation_m > 0 && prior_rotation_rad > 0)) return "pose prior sigmas must be > 0";
  if (start_iteration < 0) return "pose start_iteration must be >= 0";
  return "";
}

PoseCorrections::PoseCorrections(size_t views, const PoseRefineOptions& options)
    : o_(options), xi_(6 * views, 0.0), adam_(6 * views) {}

void PoseCorrections::Resize(size_t views) {
  xi_.resize(6 * views, 0.0);
  adam_.Resize(6 * views);
}

Vec6 PoseCorrections::correction(size_t view) const {
  Vec6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = xi_.at(6 * view + k);
  return xi;
}

SE3 PoseCorrections::Corrected(size_t view, const SE3& T_C_W) const { return SE3::Exp(correction(view)) * T_C_W; }

void PoseCorrections::Step(size_t view, const Vec6& photometric_gradient, double progress) {
  if (view >= size()) throw Error("map pose refinement: view " + std::to_string(view) + " out of range");
  const double decay = std::pow(o_.final_lr_fraction, std::clamp(progress, 0.0, 1.0));
  const Vec6 xi = correction(view);
  std::vector<double> grad(xi_.size(), 0.0);
  for (int k = 0; k < 6; ++k) {
    const double sigma = k < 3 ? o_.prior_translation_m : o_.prior_rotation_rad;
    grad[6 * view + k] = photometric_gradient[k] + o_.prior_weight * xi[k] / (sigma * sigma);
  }
  const size_t b = 6 * view;
  adam_.Step({b, b + 1, b + 2}, grad, o_.lr_translation * decay, &xi_);
  adam_.Step({b + 3, b + 4, b + 5}, grad, o_.lr_rotation * decay, &xi_);
}

SE3 InterpolateWorldCorrection(const std::vector<Timestamp>& times, const std::vector<SE3>& corrections, Timestamp t) {
  if (times.empty() || times.size() != corrections.size())
    throw Error("map pose interpolation: " + std::to_string(times.size()) + " times for " +
                std::to_string(corrections.size()) + " corrections");
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  if (it == times.begin()) return corrections.front();
  if (it == times.end()) return corrections.back();
  const size_t b = static_cast<size_t>(it - times.begin()), a = b - 1;
  const double s = double(t - times[a]) / double(times[b] - times[a]);
  const Vec6 step = (corrections[a].Inverse() * corrections[b]).Log();
  return corrections[a] * SE3::Exp(s * step);
}

}  // namespace dkvins::map
