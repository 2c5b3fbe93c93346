#include "frontend/ray_angle_mask.h"

#include "frontend/image_preprocess.h"

namespace dkvins::frontend {

bool NeedsRayAngleMask(const Camera& camera, double max_ray_angle_deg) {
  return IsFisheyeModel(camera.intrinsics().distortion) || max_ray_angle_deg < 90.0;
}

cv::Mat RayAngleMask(const Camera& camera, const RayToNormalized& to_normalized, int border_px) {
  const int w = camera.width(), h = camera.height(), b = border_px;
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  Vec2 xy;
  for (int v = b; v < h - b; ++v) {
    uchar* row = mask.ptr<uchar>(v);
    for (int u = b; u < w - b; ++u)
      if (to_normalized(camera, Vec2(u, v), &xy)) row[u] = 255;
  }
  return mask;
}

cv::Mat DetectionMask(const Camera& camera, const RayToNormalized& to_normalized, const FrontendOptions& options) {
  return NeedsRayAngleMask(camera, options.max_ray_angle_deg) ? RayAngleMask(camera, to_normalized, options.border_px)
                                                               : BorderMask(camera, options.border_px);
}

}  // namespace dkvins::frontend
