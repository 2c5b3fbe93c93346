#include "frontend/lk_flow.h"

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

}  // namespace dkvins::frontend
