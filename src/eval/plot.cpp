#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace dkvins::eval {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kGt(90, 90, 90);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

struct Range {
  double lo = 0, hi = 1;
};

// A plotting panel: pixel rectangle and data ranges, y up.
struct Panel {
  cv::Rect px;
  Range x, y;
  cv::Point Map(double vx, double vy) const {
    const double u = px.x + (vx - x.lo) / (x.hi - x.lo) * px.width;
    const double v = px.y + px.height - (vy - y.lo) / (y.hi - y.lo) * px.height;
    return cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
  }
};

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(v) < step * 1e-6) v = 0;
  return fmt::format("{:.{}f}", v, decimals);
}

void DrawAxes(cv::Mat& img, const Panel& p, const std::string& xlabel, const std::string& ylabel,
              const std::string& title) {
  const auto xt = NiceTicks(p.x.lo, p.x.hi, 7);
  const auto yt = NiceTicks(p.y.lo, p.y.hi, 6);
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
  for (double v : xt) {
    const cv::Point a = p.Map(v, p.y.lo), b = p.Map(v, p.y.hi);
    cv::line(img, a, b, kGrid, 1);
    const std::string s = TickLabel(v, xs);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, 0.45, 1, &base);
    cv::putText(img, s, cv::Point(a.x - sz.width / 2, a.y + 18), kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
  for (double v : yt) {
    const cv::Point a = p.Map(p.x.lo, v), b = p.Map(p.x.hi, v);
    cv::line(img, a, b, kGrid, 1);
    const std::string s = TickLabel(v, ys);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, 0.45, 1, &base);
    cv::putText(img, s, cv::Point(a.x - sz.width - 6, a.y + sz.height / 2), kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
  cv::rectangle(img, p.px, kBlack, 1);
  int base = 0;
  const cv::Size xs_sz = cv::getTextSize(xlabel, kFont, 0.5, 1, &base);
  cv::putText(img, xlabel, cv::Point(p.px.x + p.px.width / 2 - xs_sz.width / 2, p.px.y + p.px.height + 40), kFont,
              0.5, kBlack, 1, cv::LINE_AA);
  cv::putText(img, ylabel, cv::Point(p.px.x - 55, p.px.y - 10), kFont, 0.5, kBlack, 1, cv::LINE_AA);
  const cv::Size t_sz = cv::getTextSize(title, kFont, 0.6, 1, &base);
  cv::putText(img, title, cv::Point(p.px.x + p.px.width / 2 - t_sz.width / 2, p.px.y - 12), kFont, 0.6, kBlack, 1,
              cv::LINE_AA);
}

void DrawPolyline(cv::Mat& img, const Panel& p, const std::vector<cv::Point2d>& pts, const cv::Scalar& color,
                  int thickness) {
  std::vector<cv::Point> px;
  px.reserve(pts.size());
  for (const auto& q : pts) px.push_back(p.Map(q.x, q.y));
  if (px.size() == 1) cv::circle(img, px[0], 2, color, cv::FILLED);
  if (px.size() >= 2) cv::polylines(img, px, false, color, thickness, cv::LINE_AA);
}

void DrawLegend(cv::Mat& img, const Panel& p, const std::vector<std::pair<std::string, cv::Scalar>>& items) {
  int w = 0;
  for (const auto& it : items) {
    int base = 0;
    w = std::max(w, cv::getTextSize(it.first, kFont, 0.45, 1, &base).width);
  }
  const cv::Rect box(p.px.x + p.px.width - w - 50, p.px.y + 8, w + 42, 22 * static_cast<int>(items.size()) + 6);
  cv::rectangle(img, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, box, kBlack, 1);
  for (size_t i = 0; i < items.size(); ++i) {
    const int y = box.y + 16 + 22 * static_cast<int>(i);
    cv::line(img, cv::Point(box.x + 6, y - 4), cv::Point(box.x + 30, y - 4), items[i].second, 2, cv::LINE_AA);
    cv::putText(img, items[i].first, cv::Point(box.x + 36, y), kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
}

Range Padded(double lo, double hi) {
  if (!(hi > lo)) {
    lo -= 0.5;
    hi += 0.5;
  }
  const double pad = 0.05 * (hi - lo);
  return {lo - pad, hi + pad};
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) ticks.push_back(v);
  return ticks;
}

void PlotTrajectories(const std::string& path, const Trajectory& gt_full, const EvalResult& result,
                      const PlotOptions& opt) {
  PlotEvaluations(path, gt_full, {{"estimate", &result}}, opt);
}

namespace {
// Colours of the estimates (BGR), distinct from the grey ground truth.
const cv::Scalar kPalette[] = {cv::Scalar(200, 90, 20), cv::Scalar(30, 120, 240), cv::Scalar(60, 160, 40),
                               cv::Scalar(170, 50, 170), cv::Scalar(20, 180, 200), cv::Scalar(120, 80, 40)};
const cv::Scalar kGtTop(40, 40, 40);

cv::Scalar EstColor(size_t k) { return kPalette[k % (sizeof(kPalette) / sizeof(kPalette[0]))]; }

// Start: filled circle; end: filled square (outlined so they show on any line).
void DrawStartEnd(cv::Mat& img, const Panel& p, const std::vector<cv::Point2d>& pts, const cv::Scalar& color) {
  if (pts.empty()) return;
  const cv::Point a = p.Map(pts.front().x, pts.front().y), b = p.Map(pts.back().x, pts.back().y);
  cv::circle(img, a, 6, color, cv::FILLED, cv::LINE_AA);
  cv::circle(img, a, 6, kBlack, 1, cv::LINE_AA);
  const cv::Rect sq(b.x - 5, b.y - 5, 11, 11);
  cv::rectangle(img, sq, color, cv::FILLED);
  cv::rectangle(img, sq, kBlack, 1);
}

// Equal-aspect view of two coordinates (axis a, axis b) of the ground truth and the estimates.
void DrawView(cv::Mat& img, const cv::Rect& px, int a, int b, const std::string& title, const Trajectory& gt,
              const std::vector<NamedResult>& results) {
  auto project = [&](const Trajectory& t) {
    std::vector<cv::Point2d> v;
    v.reserve(t.size());
    for (const auto& p : t) v.emplace_back(p.T_W_B.t()[a], p.T_W_B.t()[b]);
    return v;
  };
  const std::vector<cv::Point2d> gt_v = project(gt);
  std::vector<std::vector<cv::Point2d>> est_v;
  for (const auto& r : results) est_v.push_back(project(r.result->ate.matched.est));
  double lo0 = 1e300, hi0 = -1e300, lo1 = 1e300, hi1 = -1e300;
  auto grow = [&](const std::vector<cv::Point2d>& v) {
    for (const auto& q : v) lo0 = std::min(lo0, q.x), hi0 = std::max(hi0, q.x), lo1 = std::min(lo1, q.y), hi1 = std::max(hi1, q.y);
  };
  grow(gt_v);
  for (const auto& v : est_v) grow(v);
  if (lo0 > hi0) lo0 = lo1 = 0, hi0 = hi1 = 1;
  // Equal aspect: metres per pixel the same on both axes.
  const double mpp = std::max({(hi0 - lo0) / px.width, (hi1 - lo1) / px.height, 1e-3 / px.width}) * 1.12;
  const double c0 = 0.5 * (lo0 + hi0), c1 = 0.5 * (lo1 + hi1);
  Panel view{px, {c0 - mpp * px.width / 2, c0 + mpp * px.width / 2}, {c1 - mpp * px.height / 2, c1 + mpp * px.height / 2}};
  const char* names = "xyz";
  DrawAxes(img, view, fmt::format("{} [m]", names[a]), fmt::format("{} [m]", names[b]), title);
  // Estimates first, then the ground truth thin on top: on loops it stays visible.
  for (size_t k = 0; k < est_v.size(); ++k) DrawPolyline(img, view, est_v[k], EstColor(k), 2);
  DrawPolyline(img, view, gt_v, kGtTop, 1);
  for (size_t k = 0; k < est_v.size(); ++k) DrawStartEnd(img, view, est_v[k], EstColor(k));
  DrawStartEnd(img, view, gt_v, kGt);
}

// Error over time of every estimate (per-pose values of `errors`), time from the first gt pose.
void DrawErrors(cv::Mat& img, const cv::Rect& px, const std::string& title, const std::string& ylabel,
                Timestamp t0, const std::vector<NamedResult>& results,
                const std::function<const std::vector<double>&(const EvalResult&)>& errors) {
  std::vector<std::vector<cv::Point2d>> series;
  double tmax = 1e-3, emax = 0;
  for (const auto& r : results) {
    const auto& m = r.result->ate.matched;
    const auto& e = errors(*r.result);
    std::vector<cv::Point2d> s;
    for (size_t i = 0; i < m.gt.size() && i < e.size(); ++i) {
      s.emplace_back(ToSeconds(m.gt[i].t - t0), e[i]);
      tmax = std::max(tmax, s.back().x);
      emax = std::max(emax, e[i]);
    }
    series.push_back(std::move(s));
  }
  Panel p{px, Padded(0, tmax), Padded(0, emax)};
  p.x.lo = 0;
  p.y.lo = 0;
  DrawAxes(img, p, "time since the first ground-truth pose [s]", ylabel, title);
  for (size_t k = 0; k < series.size(); ++k) DrawPolyline(img, p, series[k], EstColor(k), 1);
}
}  // namespace

void PlotEvaluations(const std::string& path, const Trajectory& gt_full, const std::vector<NamedResult>& results,
                     const PlotOptions& opt) {
  if (results.empty()) throw DataError(path + ": nothing to plot");
  cv::Mat img(opt.height, opt.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int top = 75, gap_x = 110, gap_y = 110, left = 80, bottom = 60;
  const int pw = (opt.width - left - gap_x - 30) / 2, ph = (opt.height - top - gap_y - bottom) / 2;
  const cv::Rect r00(left, top, pw, ph), r01(left + pw + gap_x, top, pw, ph);
  const cv::Rect r10(left, top + ph + gap_y, pw, ph), r11(left + pw + gap_x, top + ph + gap_y, pw, ph);
  const std::string align = ToString(results.front().result->options.alignment);
  DrawView(img, r00, 0, 1, "top view (x-y), estimates aligned: " + align, gt_full, results);
  DrawView(img, r10, 0, 2, "side view (x-z)", gt_full, results);
  const Timestamp t0 = gt_full.empty() ? 0 : gt_full.front().t;
  std::string ate, rot;
  for (const auto& r : results) {
    ate += fmt::format("{}{:.3f}", ate.empty() ? "" : " / ", r.result->ate.stats.rmse);
    rot += fmt::format("{}{:.2f}", rot.empty() ? "" : " / ", r.result->ate.rot_stats.rmse);
  }
  DrawErrors(img, r01, "translation error over time (ATE rmse " + ate + " m)", "error [m]", t0, results,
             [](const EvalResult& e) -> const std::vector<double>& { return e.ate.errors; });
  DrawErrors(img, r11, "rotation error over time (rmse " + rot + " deg)", "error [deg]", t0, results,
             [](const EvalResult& e) -> const std::vector<double>& { return e.ate.rot_errors_deg; });
  std::vector<std::pair<std::string, cv::Scalar>> legend{{"ground truth (o start, [] end)", kGtTop}};
  for (size_t k = 0; k < results.size(); ++k) legend.emplace_back(results[k].name, EstColor(k));
  DrawLegend(img, Panel{r01, {}, {}}, legend);
  if (!opt.title.empty()) cv::putText(img, opt.title, cv::Point(left, 25), kFont, 0.65, kBlack, 1, cv::LINE_AA);

  // Encode in memory, then write atomically.
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw DataError(fmt::format("{}: PNG encoding failed", path));
  WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace dkvins::eval
