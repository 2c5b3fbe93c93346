// Shi-Tomasi corners scored only near the pixels a mask leaves free: the KLT tracker's mask
// (circles of min_distance around the tracked features, the border) leaves a fraction of the
// image, and cv::goodFeaturesToTrack would score every pixel (with a scalar box filter in
// double) before discarding the masked ones.
#pragma once
#include <vector>

#include <opencv2/core.hpp>

namespace dkvins::frontend {

// The corners of cv::goodFeaturesToTrack(img, corners, max_corners, quality_level, min_distance,
// mask) with its defaults (block 3, gradient 3, min-eigenvalue score), in the same order: the
// score (MinEigenValWhere, min_eigen_val.h) at the free pixels and their neighbours only, then OpenCV's steps
// (threshold relative to the best free score, 3x3 non-maximum suppression, sort by score with
// ties by raster position, last first, the min-distance grid). img: CV_8UC1; mask: CV_8UC1 of
// img's size (non-zero = free), or empty (all free). max_corners <= 0: no limit.
// scored_fraction, when given, receives the part of the image's pixels whose score was needed.
std::vector<cv::Point2f> GoodFeaturesInMask(const cv::Mat& img, const cv::Mat& mask, int max_corners,
                                            double quality_level, double min_distance,
                                            double* scored_fraction = nullptr);

}  // namespace dkvins::frontend
