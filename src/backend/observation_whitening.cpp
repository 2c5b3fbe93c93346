#include "backend/observation_whitening.h"

#include <cmath>

#include "backend/reprojection_factors.h"

namespace dkvins::backend {

ObservationWhitening::ObservationWhitening(const std::vector<CameraCalibration>& cameras, double focal_px,
                                           double sigma_px, bool by_lens) {
  ReprojectionNoise noise;
  noise.focal_px = focal_px;
  noise.sigma_px = sigma_px;
  noise.SqrtInformation();  // throws ConfigError naming the bad value
  focal_px_ = focal_px;
  sigma_px_ = sigma_px;
  for (const CameraCalibration& c : cameras) {
    lenses_.push_back(c.camera);
    per_observation_.push_back(by_lens && IsFisheyeModel(c.camera.intrinsics().distortion));
  }
}

bool ObservationWhitening::PerObservation(int c) const {
  return c >= 0 && c < static_cast<int>(per_observation_.size()) && per_observation_[c];
}

Mat2 ObservationWhitening::At(int c, const Vec2& xy) const {
  const Mat2 single = (focal_px_ / sigma_px_) * Mat2::Identity();
  if (!PerObservation(c)) return single;
  Vec2 uv;
  Mat2 J;
  if (!lenses_[c].DistortFromNormalized(xy, &uv, &J) || !J.allFinite() || !(std::abs(J.determinant()) > 0.0))
    return single;
  return J / sigma_px_;
}

double ObservationWhitening::NormalizedError(int c, const Vec2& xy_predicted, const Vec2& xy_observed) const {
  const Vec2 d = xy_predicted - xy_observed;
  if (!PerObservation(c)) return d.norm();
  return (At(c, xy_observed) * d).norm() * sigma_px_ / focal_px_;
}

}  // namespace dkvins::backend
