#include "frontend/lk_flow.h"

#include <cmath>

#include <opencv2/video/tracking.hpp>

#include "frontend/lk_core.h"

namespace dkvins::frontend {

std::vector<cv::Mat> BuildLkPyramid(const cv::Mat& img, const FrontendOptions& opt, LkPyramid kind) {
  std::vector<cv::Mat> pyr;
  cv::buildOpticalFlowPyramid(img, pyr, cv::Size(opt.klt_window, opt.klt_window), opt.pyramid_levels,
                              kind == LkPyramid::kWithDerivatives);
  return pyr;
}

namespace {

// One pyramidal LK pass from `from` (guesses and results in *to) by opt.lk_implementation.
void PyramidalLk(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                 const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to, std::vector<uchar>* status,
                 const FrontendOptions& opt, int levels) {
  if (opt.lk_implementation == "own") {
    LkParams p;
    p.window = opt.klt_window;
    p.max_level = levels;
    p.max_iterations = opt.klt_max_iterations;
    p.epsilon = opt.klt_epsilon;
    *status = TrackLkPyramid(from_pyr, to_pyr, from, to, p);
    return;
  }
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.klt_max_iterations,
                              opt.klt_epsilon);
  // No error output: OpenCV would spend one more pass over each window computing it.
  cv::calcOpticalFlowPyrLK(from_pyr, to_pyr, from, *to, *status, cv::noArray(),
                           cv::Size(opt.klt_window, opt.klt_window), levels, crit, cv::OPTFLOW_USE_INITIAL_FLOW);
}

}  // namespace

std::vector<char> FollowLk(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                           const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to,
                           const FrontendOptions& opt, bool back_check, int max_level) {
  std::vector<char> ok(from.size(), 0);
  if (from.empty()) return ok;
  const int levels = max_level < 0 ? opt.pyramid_levels : max_level;
  std::vector<uchar> st_fwd, st_bwd;
  PyramidalLk(from_pyr, to_pyr, from, to, &st_fwd, opt, levels);
  std::vector<cv::Point2f> back = from;
  if (back_check)
    PyramidalLk(to_pyr, from_pyr, *to, &back, &st_bwd, opt, levels);
  else
    st_bwd.assign(from.size(), 1);  // back == from: the distance check below passes
  const double fb2 = opt.fb_threshold_px * opt.fb_threshold_px;
  for (size_t k = 0; k < from.size(); ++k) {
    const double dx = back[k].x - from[k].x, dy = back[k].y - from[k].y;
    ok[k] = st_fwd[k] && st_bwd[k] && !(dx * dx + dy * dy > fb2);
  }
  return ok;
}

namespace {

// The rows `rows` of points as their own vector.
std::vector<cv::Point2f> Rows(const std::vector<cv::Point2f>& points, const std::vector<size_t>& rows) {
  std::vector<cv::Point2f> out;
  out.reserve(rows.size());
  for (size_t i : rows) out.push_back(points[i]);
  return out;
}

}  // namespace

std::vector<char> FollowLkSeeded(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                                 const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& seed,
                                 const std::vector<char>& has_seed, std::vector<cv::Point2f>* to,
                                 const FrontendOptions& opt, bool back_check, int seeded_levels) {
  std::vector<char> ok(from.size(), 0);
  std::vector<size_t> seeded, rest;
  for (size_t i = 0; i < from.size(); ++i) (has_seed[i] ? seeded : rest).push_back(i);
  if (!seeded.empty()) {
    std::vector<cv::Point2f> s_to = Rows(seed, seeded);
    const std::vector<char> s_ok = FollowLk(from_pyr, to_pyr, Rows(from, seeded), &s_to, opt, back_check, seeded_levels);
    for (size_t k = 0; k < seeded.size(); ++k) {
      if (!s_ok[k]) continue;
      (*to)[seeded[k]] = s_to[k];
      ok[seeded[k]] = 1;
    }
    rest.clear();
    for (size_t i = 0; i < from.size(); ++i)
      if (!ok[i]) rest.push_back(i);
  }
  if (rest.empty()) return ok;
  std::vector<cv::Point2f> r_to = Rows(*to, rest);
  const std::vector<char> r_ok = FollowLk(from_pyr, to_pyr, Rows(from, rest), &r_to, opt, back_check);
  for (size_t k = 0; k < rest.size(); ++k) {
    (*to)[rest[k]] = r_to[k];
    ok[rest[k]] = r_ok[k];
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
