#include "loop/epipolar_check.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>

#include "core/error.h"

namespace dkvins::loop {

EpipolarResult FundamentalRansac(const std::vector<Vec2>& a, const std::vector<Vec2>& b, double focal_px,
                                 double threshold_px, double confidence, int max_iterations) {
  if (a.size() != b.size())
    throw DataError("fundamental RANSAC: " + std::to_string(a.size()) + " vs " + std::to_string(b.size()) + " points");
  if (!(focal_px > 0) || !(threshold_px > 0)) throw DataError("fundamental RANSAC: focal and threshold must be > 0");
  EpipolarResult r;
  r.inlier.assign(a.size(), 0);
  if (a.size() < 8) return r;
  std::vector<cv::Point2d> pa, pb;
  pa.reserve(a.size());
  pb.reserve(b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    if (!a[k].allFinite() || !b[k].allFinite()) throw DataError("fundamental RANSAC: non-finite point");
    pa.emplace_back(focal_px * a[k].x(), focal_px * a[k].y());
    pb.emplace_back(focal_px * b[k].x(), focal_px * b[k].y());
  }
  cv::Mat mask;
  cv::Mat F = cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, threshold_px, confidence, max_iterations, mask);
  if (F.empty() || mask.empty()) return r;
  F = F.rowRange(0, 3).clone();  // up to 3 stacked solutions (7-point case): the mask is the first's
  for (size_t k = 0; k < a.size(); ++k) r.inlier[k] = mask.at<std::uint8_t>(static_cast<int>(k)) != 0;
  // The minimal-sample model leaves true matches out: refit (normalized 8-point least squares)
  // on the inliers and re-select with the larger of the two point-to-epipolar-line distances.
  for (int it = 0; it < 2; ++it) {
    std::vector<cv::Point2d> ia, ib;
    for (size_t k = 0; k < a.size(); ++k)
      if (r.inlier[k]) {
        ia.push_back(pa[k]);
        ib.push_back(pb[k]);
      }
    if (ia.size() < 8) break;
    const cv::Mat F2 = cv::findFundamentalMat(ia, ib, cv::FM_8POINT);
    if (F2.empty()) break;
    Eigen::Matrix3d Fe;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Fe(i, j) = F2.at<double>(i, j);
    std::vector<std::uint8_t> next(a.size(), 0);
    int count = 0;
    for (size_t k = 0; k < a.size(); ++k) {
      const Eigen::Vector3d xa(pa[k].x, pa[k].y, 1.0), xb(pb[k].x, pb[k].y, 1.0);
      const Eigen::Vector3d lb = Fe * xa, la = Fe.transpose() * xb;  // x_b^T F x_a = 0
      const double e = xb.dot(lb);
      const double d = std::max(std::abs(e) / lb.head<2>().norm(), std::abs(e) / la.head<2>().norm());
      next[k] = d < threshold_px;
      count += next[k];
    }
    int before = 0;
    for (auto v : r.inlier) before += v;
    if (count < before) break;  // keep the RANSAC selection if the refit is worse
    r.inlier = std::move(next);
  }
  for (auto v : r.inlier) r.inliers += v;
  r.ok = true;
  return r;
}

}  // namespace dkvins::loop
