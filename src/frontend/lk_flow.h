// Pyramidal Lucas-Kanade with a forward-backward check (Bouguet's pyramidal LK,
// cv::calcOpticalFlowPyrLK): the one place where the trackers follow points by optical flow.
// Used by KltTracker (temporal and stereo) and by MatchingTracker between descriptor frames.
#pragma once
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/camera.h"
#include "core/types.h"
#include "frontend/frontend_options.h"

namespace dkvins::frontend {

// Image pyramid with the window and levels of `opt` (klt_window, pyramid_levels). A pyramid that
// LK only tracks into (never from) needs no stored derivatives: kImagesOnly skips their Scharr
// filtering (a right stereo image).
enum class LkPyramid { kWithDerivatives, kImagesOnly };
std::vector<cv::Mat> BuildLkPyramid(const cv::Mat& img, const FrontendOptions& opt,
                                    LkPyramid kind = LkPyramid::kWithDerivatives);

// Follows points `from` of from_pyr into to_pyr. `to` holds the initial guesses on entry and the
// results on exit. ok[k] is set when the forward LK converged and, with back_check, the backward
// LK from to[k] lands within fb_threshold_px of from[k]. The caller checks image bounds.
// max_level: the coarsest pyramid level searched (-1: opt.pyramid_levels).
std::vector<char> FollowLk(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                           const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to,
                           const FrontendOptions& opt, bool back_check, int max_level = -1);

// FollowLk where some points have a seed (e.g. the previous stereo disparity): those start there
// and search only levels 0..seeded_levels; where that fails, and for the unseeded points, LK
// starts at the guess in *to and searches every level. seed[k] is used when has_seed[k].
std::vector<char> FollowLkSeeded(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                                 const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& seed,
                                 const std::vector<char>& has_seed, std::vector<cv::Point2f>* to,
                                 const FrontendOptions& opt, bool back_check, int seeded_levels);

// Where the normalized point xy appears after the rotation R, as an LK start (a gyro hint, or
// the stereo pair's rotation at infinite depth); through the camera's model, so fisheye rays
// past 90 deg too. False when the ray does not project or lands outside the image.
bool ProjectRotated(const Mat3& R, const Vec2& xy, const Camera& cam, cv::Point2f* uv);

// An OpenCV point as the Eigen vector the rest of dkvins uses.
inline Vec2 ToVec(const cv::Point2f& p) { return Vec2(p.x, p.y); }

// The bounds test of a followed point: finite and at least border_px inside cam's image.
bool InsideBorder(const cv::Point2f& p, const Camera& cam, double border_px);

}  // namespace dkvins::frontend
