#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace dkvins::eval {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kGt(90, 90, 90), kEst(200, 90, 20), kErr(40, 40, 210);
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
  cv::Mat img(opt.height, opt.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto& m = result.ate.matched;
  std::vector<cv::Point2d> gt_xy, est_xy, err_t;
  for (const auto& p : gt_full) gt_xy.emplace_back(p.T_W_B.t().x(), p.T_W_B.t().y());
  for (const auto& p : m.est) est_xy.emplace_back(p.T_W_B.t().x(), p.T_W_B.t().y());
  const Timestamp t0 = m.gt.empty() ? 0 : m.gt.front().t;
  for (size_t i = 0; i < m.gt.size() && i < result.ate.errors.size(); ++i)
    err_t.emplace_back(ToSeconds(m.gt[i].t - t0), result.ate.errors[i]);

  // Left panel: equal aspect top view.
  const int top = 75, bottom = 70, left = 80;
  const int panel_h = opt.height - top - bottom;
  const int left_w = std::min(panel_h, opt.width / 2 - left - 20);
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
  for (const auto* v : {&gt_xy, &est_xy})
    for (const auto& q : *v) {
      xlo = std::min(xlo, q.x), xhi = std::max(xhi, q.x), ylo = std::min(ylo, q.y), yhi = std::max(yhi, q.y);
    }
  if (xlo > xhi) xlo = ylo = 0, xhi = yhi = 1;
  const double span = std::max({xhi - xlo, yhi - ylo, 1e-3}) * 1.1;
  const double cx = 0.5 * (xlo + xhi), cy = 0.5 * (ylo + yhi);
  const double sx = span * left_w / std::max(1, std::min(left_w, panel_h));
  const double sy = span * panel_h / std::max(1, std::min(left_w, panel_h));
  Panel view{cv::Rect(left, top, left_w, panel_h), {cx - sx / 2, cx + sx / 2}, {cy - sy / 2, cy + sy / 2}};
  DrawAxes(img, view, "x [m]", "y [m]", "top view (estimate aligned: " + ToString(result.options.alignment) + ")");
  DrawPolyline(img, view, gt_xy, kGt, 2);
  DrawPolyline(img, view, est_xy, kEst, 2);
  DrawLegend(img, view, {{"ground truth", kGt}, {"estimate", kEst}});

  // Right panel: translation error over time.
  const int rx = left + left_w + 110;
  const int rw = opt.width - rx - 30;
  double tmax = err_t.empty() ? 1 : err_t.back().x, emax = 0;
  for (const auto& q : err_t) emax = std::max(emax, q.y);
  Panel err{cv::Rect(rx, top, std::max(rw, 50), panel_h), Padded(0, tmax), Padded(0, emax)};
  err.y.lo = 0;
  DrawAxes(img, err, "time since first matched pose [s]", "error [m]",
           fmt::format("translation error: ATE rmse {:.4f} m, n = {}", result.ate.stats.rmse, result.ate.stats.count));
  DrawPolyline(img, err, err_t, kErr, 1);
  if (emax > 0) {
    const cv::Point a = err.Map(err.x.lo, result.ate.stats.rmse), b = err.Map(err.x.hi, result.ate.stats.rmse);
    cv::line(img, a, b, kEst, 1, cv::LINE_AA);
  }
  DrawLegend(img, err, {{"|p_est - p_gt|", kErr}, {"rmse", kEst}});
  if (!opt.title.empty()) cv::putText(img, opt.title, cv::Point(left, 25), kFont, 0.65, kBlack, 1, cv::LINE_AA);

  // Encode in memory, then write atomically.
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw DataError(fmt::format("{}: PNG encoding failed", path));
  const std::string tmp = path + ".tmp";
  {
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw DataError(fmt::format("{}: cannot write plot", path));
    const bool ok = std::fwrite(png.data(), 1, png.size(), f) == png.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) {
      std::remove(tmp.c_str());
      throw DataError(fmt::format("{}: writing plot failed", path));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw DataError(fmt::format("{}: cannot rename plot into place: {}", path, ec.message()));
  }
}

}  // namespace dkvins::eval
