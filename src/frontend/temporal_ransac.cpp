#include "frontend/temporal_ransac.h"

#include <opencv2/calib3d.hpp>

namespace dkvins::frontend {

std::vector<char> FundamentalInliers(const std::vector<Vec2>& x0, const std::vector<Vec2>& x1, const cv::Size& image,
                                     const FrontendOptions& opt) {
  std::vector<char> keep(x0.size(), 1);
  if (x0.size() < 8 || x1.size() != x0.size()) return keep;
  const double f = opt.ransac_focal_px, cx = 0.5 * image.width, cy = 0.5 * image.height;
  std::vector<cv::Point2f> a, b;
  a.reserve(x0.size());
  b.reserve(x0.size());
  for (size_t k = 0; k < x0.size(); ++k) {
    a.emplace_back(static_cast<float>(f * x0[k].x() + cx), static_cast<float>(f * x0[k].y() + cy));
    b.emplace_back(static_cast<float>(f * x1[k].x() + cx), static_cast<float>(f * x1[k].y() + cy));
  }
  std::vector<uchar> inlier;
  const cv::Mat F = cv::findFundamentalMat(a, b, cv::FM_RANSAC, opt.ransac_threshold_px, 0.99, inlier);
  if (F.empty() || inlier.size() != x0.size()) return keep;  // degenerate: keep all
  for (size_t k = 0; k < x0.size(); ++k) keep[k] = inlier[k] != 0;
  return keep;
}

}  // namespace dkvins::frontend
