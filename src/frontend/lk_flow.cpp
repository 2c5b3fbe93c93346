#include "frontend/lk_flow.h"

#include <cmath>

#include <opencv2/video/tracking.hpp>

namespace dkvins::frontend {

std::vector<cv::Mat> BuildLkPyramid(const cv::Mat& img, const FrontendOptions& opt, LkPyramid kind) {
  std::vector<cv::Mat> pyr;
  cv::buildOpticalFlowPyramid(img, pyr, cv::Size(opt.klt_window, opt.klt_window), opt.pyramid_levels,
                              kind == LkPyramid::kWithDerivatives);
  return pyr;
}

std::vector<char> FollowLk(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                           const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to,
                           const FrontendOptions& opt, bool back_check) {
  std::vector<char> ok(from.size(), 0);
  if (from.empty()) return ok;
  const cv::Size win(opt.klt_window, opt.klt_window);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.klt_max_iterations,
                              opt.klt_epsilon);
  std::vector<uchar> st_fwd, st_bwd;
  // No error output: OpenCV would spend one more pass over each window computing it.
  cv::calcOpticalFlowPyrLK(from_pyr, to_pyr, from, *to, st_fwd, cv::noArray(), win, opt.pyramid_levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  std::vector<cv::Point2f> back = from;
  if (back_check)
    cv::calcOpticalFlowPyrLK(to_pyr, from_pyr, *to, back, st_bwd, cv::noArray(), win, opt.pyramid_levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
  else
    st_bwd.assign(from.size(), 1);  // back == from: the distance check below passes
  const double fb2 = opt.fb_threshold_px * opt.fb_threshold_px;
  for (size_t k = 0; k < from.size(); ++k) {
    const double dx = back[k].x - from[k].x, dy = back[k].y - from[k].y;
    ok[k] = st_fwd[k] && st_bwd[k] && !(dx * dx + dy * dy > fb2);
  }
  return ok;
}

bool ProjectRotated(const Mat3& R, const Vec2& xy, const Camera& cam, cv::Point2f* uv) {
  Vec2 p;
  if (!cam.Project(R * Vec3(xy.x(), xy.y(), 1.0), &p) || !cam.InImage(p)) return false;
  *uv = cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
  return true;
}

bool InsideBorder(const cv::Point2f& p, const Camera& cam, double border_px) {
  return std::isfinite(p.x) && std::isfinite(p.y) && p.x >= border_px && p.y >= border_px &&
         p.x <= cam.width() - 1 - border_px && p.y <= cam.height() - 1 - border_px;
}

}  // namespace dkvins::frontend
