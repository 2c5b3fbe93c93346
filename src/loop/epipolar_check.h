// Epipolar verification of 2D-2D matches between two keyframes, for loop candidates without
// enough 3D points for PnP (monocular, sparse depth) or as an extra gate before PnP.
//
// Fundamental-matrix RANSAC (Hartley & Zisserman, Multiple View Geometry, Sec. 11.6) on the
// normalized undistorted coordinates scaled by the focal length of a virtual pinhole, so the
// threshold is in pixels regardless of the distortion model. With calibrated coordinates an
// essential matrix would suffice; F (7 DoF) makes no assumption on the calibration quality and
// its inlier count is what the gate needs.
#pragma once
#include <cstdint>
#include <vector>

#include "core/lie.h"

namespace dkvins::loop {

struct EpipolarResult {
  int inliers = 0;                   // matches within threshold_px of their epipolar line
  std::vector<std::uint8_t> inlier;  // per match
  bool ok = false;                   // RANSAC found a model (needs >= 8 matches)
};

// a[k] <-> b[k]: normalized coordinates of the k-th match. RANSAC (OpenCV, 7-point samples,
// distance to the epipolar line), then two least-squares refits on the inliers. Deterministic
// (OpenCV's RANSAC draws from a fixed seed).
EpipolarResult FundamentalRansac(const std::vector<Vec2>& a, const std::vector<Vec2>& b, double focal_px,
                                 double threshold_px, double confidence = 0.999, int max_iterations = 200);

}  // namespace dkvins::loop
