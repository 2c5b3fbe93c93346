#include "pipeline/calibration_scales.h"

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::pipeline {

double FocalLengthAtCentre(const Camera& camera) {
  Vec2 uv;
  Mat23 J;
  if (!camera.Project(Vec3(0, 0, 1), &uv, &J)) throw ConfigError("camera calibration: the optical axis does not project");
  return 0.5 * (J(0, 0) + J(1, 1));
}

std::string ApplyCalibrationScales(SystemConfig* config, const std::vector<CameraCalibration>& cams) {
  if (cams.empty() || !(config->focal_px_from_calibration || config->ransac_focal_px_from_calibration)) return "";
  const double f = FocalLengthAtCentre(cams[0].camera);
  std::string set;
  if (config->focal_px_from_calibration) {
    config->estimator.focal_px = f;
    set = "estimator.focal_px";
  }
  if (config->ransac_focal_px_from_calibration) {
    config->frontend.ransac_focal_px = f;
    set += std::string(set.empty() ? "" : " and ") + "frontend.ransac_focal_px";
  }
  return fmt::format("{} {:.1f} px: cam0's focal length at the image centre (not set in the config)", set, f);
}

}  // namespace dkvins::pipeline
