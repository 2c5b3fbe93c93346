// Temporal outlier rejection shared by the trackers: fundamental-matrix RANSAC (Hartley &
// Zisserman, MVG, sec. 11.6) on undistorted normalized points mapped to a virtual pinhole with
// focal length ransac_focal_px centred in the image, so that the threshold is in pixels and
// free of the lens distortion.
#pragma once
#include <vector>

#include <opencv2/core.hpp>

#include "core/types.h"
#include "frontend/frontend_options.h"

namespace dkvins::frontend {

// Inlier flags of the pairs x0[k] (previous frame) <-> x1[k] (this frame); all true when there are
// fewer than 8 pairs or the estimate is degenerate. image: the camera's size (the virtual centre).
std::vector<char> FundamentalInliers(const std::vector<Vec2>& x0, const std::vector<Vec2>& x1, const cv::Size& image,
                                     const FrontendOptions& opt);

}  // namespace dkvins::frontend
