// The Shi-Tomasi score of OpenCV (cv::cornerMinEigenVal, block 3, Sobel 3) computed bit for bit,
// but rounded and finished only where a caller needs it (masked_corners.h).
#pragma once
#include <opencv2/core.hpp>

namespace dkvins::frontend {

// cv::cornerMinEigenVal(img, eig, 3, 3) bit for bit wherever need is non-zero (finished in chunks
// of 8 pixels; the other pixels are left undefined). img, need: CV_8UC1 of one size.
cv::Mat MinEigenValWhere(const cv::Mat& img, const cv::Mat& need);

}  // namespace dkvins::frontend
