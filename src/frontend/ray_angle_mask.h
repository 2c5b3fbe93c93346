// Where a tracker may detect new corners in a fisheye image: the pixels whose ray the front end
// keeps (RayToNormalized: within frontend.max_ray_angle_deg of the optical axis, in front of the
// camera) and at least border_px from the image border.
//
// Why: a corner detector asked for N corners over the whole image and filtered afterwards keeps
// only the share of them inside the ray cone. On TUM-VI's 512x512 lens the 60 deg cone is a disk
// of ~200 px radius, 48 % of the image, and KLT kept 76 of its 150 features per frame (the
// 752x480 pinhole: 147); with the mask the detector spends all of them inside the cone.
#pragma once
#include <opencv2/core.hpp>

#include "camera/camera.h"
#include "frontend/epipolar.h"
#include "frontend/frontend_options.h"

namespace dkvins::frontend {

// Whether the mask can differ from the plain border rectangle: fisheye models, or a ray
// cone narrower than 90 deg. Pinhole lenses at the default 90 deg keep the rectangle (no cost).
bool NeedsRayAngleMask(const Camera& camera, double max_ray_angle_deg);

// CV_8UC1, camera.width() x camera.height(): 255 where a corner may be detected, else 0.
// Tested at every pixel centre (a 512x512 fisheye: ~30 ms, once per tracker).
cv::Mat RayAngleMask(const Camera& camera, const RayToNormalized& to_normalized, int border_px);

// A detector's mask for a tracker that always passes one (the matching trackers): the ray-angle
// mask where NeedsRayAngleMask, else the plain border rectangle (image_preprocess.h).
cv::Mat DetectionMask(const Camera& camera, const RayToNormalized& to_normalized, const FrontendOptions& options);

}  // namespace dkvins::frontend
