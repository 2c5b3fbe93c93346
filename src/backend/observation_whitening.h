// Square-root information W of a feature observation in the normalized image plane, for the
// reprojection residual r = W (xy_predicted - xy_observed) (backend/reprojection_factors.h).
//
// The front end measures a feature in raw pixels with noise sigma_px and hands over its
// normalized coordinates xy = (x/z, y/z). To first order a pixel error du moves xy by J^-1 du,
// J = d uv / d xy at the observation (Camera::DistortFromNormalized), so the information of xy
// is J^T J / sigma_px^2 and W = J / sigma_px whitens the residual back to pixels over sigma.
//
// Pinhole lenses (none, radtan): J stays near focal * I over most of the image (EuRoC cam0:
// 0.65-0.73 focal at the image corners), and they keep one W = (focal_px / sigma_px) I for every
// observation, as before. Fisheye lenses (equidistant, double sphere, extended unified): the
// pixels per normalized unit fall as cos^2(theta) radially and ~theta cos(theta) / sin(theta)
// tangentially (equidistant: r_px = f theta against r_xy = tan theta), 4x and 1.65x at 60 deg,
// so a single W over-weights the outer image up to 16x in information; there W comes from the
// lens per observation (EstimatorOptions::whiten_by_lens; false keeps the single W).
#pragma once
#include <vector>

#include "camera/camera.h"
#include "core/types.h"

namespace dkvins::backend {

class ObservationWhitening {
 public:
  ObservationWhitening() = default;
  // focal_px / sigma_px: the single W (ReprojectionNoise). by_lens: per-observation W for the
  // fisheye models among cameras (cam0, cam1, ...).
  ObservationWhitening(const std::vector<CameraCalibration>& cameras, double focal_px, double sigma_px, bool by_lens);

  // Whether camera c weighs each observation by its lens (a fisheye model and by_lens).
  bool PerObservation(int c) const;
  // W of an observation xy of camera c. Falls back to the single W where the lens Jacobian is
  // not available (xy outside the model's valid region).
  Mat2 At(int c, const Vec2& xy) const;
  // |xy_predicted - xy_observed| in normalized units at focal_px: the plain norm for a single W,
  // |W (xy_predicted - xy_observed)| * sigma_px / focal_px per observation (for outlier tests
  // with a threshold in pixels / focal_px).
  double NormalizedError(int c, const Vec2& xy_predicted, const Vec2& xy_observed) const;

 private:
  std::vector<Camera> lenses_;  // cameras weighed per observation; others: width 0 placeholders
  std::vector<bool> per_observation_;
  double focal_px_ = 460.0;
  double sigma_px_ = 1.5;
};

}  // namespace dkvins::backend
