// Shi-Tomasi corners computed only where a mask lets new corners in. Gives what
// cv::goodFeaturesToTrack(img, corners, max_corners, quality, min_distance, mask) gives (block 3,
// Sobel 3, no Harris): minimum eigenvalue of the structure tensor, threshold relative to the
// strongest response inside the mask, 3x3 non-maximum suppression, strongest first, greedy
// minimum distance. The difference is cost: the eigenvalue image is computed only on the cells
// (cell_px squares) that hold a mask pixel, so a frame whose tracks already cover most of the
// image pays for the uncovered part only.
#pragma once
#include <vector>

#include <opencv2/core.hpp>

namespace dkvins {

// img: 8-bit gray; mask: 8-bit, same size (non-zero = allowed), must not be empty.
std::vector<cv::Point2f> DetectShiTomasiInMask(const cv::Mat& img, const cv::Mat& mask, int max_corners,
                                               double quality_level, double min_distance, int cell_px = 32);

}  // namespace dkvins
