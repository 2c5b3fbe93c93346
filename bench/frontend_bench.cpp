#include "frontend_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "eval/metrics.h"
#include "eval/plot.h"
#include "frontend/epipolar.h"
#include "frontend/tracker.h"
#include "io/euroc_dataset.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"

namespace dkvins::bench {
using pipeline::FrameInput;
using pipeline::OpenImageDataset;
using pipeline::RunOptions;
using pipeline::RunResult;
using pipeline::RunVio;
using pipeline::SystemConfig;

namespace {

namespace fs = std::filesystem;

// Linear-interpolation quantile of unsorted values (numpy's default), 0 for none.
double Quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double Ratio(double num, double den) { return den > 0 ? num / den : 0.0; }

// Ground-truth body pose at t: linear in position, slerp in rotation; false outside the span
// (1 ms of slack at both ends, for stamps rounded differently from the images').
bool GroundTruthAt(const std::vector<GroundTruthState>& gt, Timestamp t, SE3* T_W_B) {
  constexpr Timestamp kSlack = 1'000'000;
  if (gt.empty() || t < gt.front().t - kSlack || t > gt.back().t + kSlack) return false;
  auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const GroundTruthState& s, Timestamp x) { return s.t < x; });
  if (it == gt.end()) {
    *T_W_B = gt.back().T_W_B;
    return true;
  }
  if (it == gt.begin() || it->t == t) {
    *T_W_B = it->T_W_B;
    return true;
  }
  const auto& a = *(it - 1);
  const auto& b = *it;
  const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  *T_W_B = SE3(a.T_W_B.so3().slerp(f, b.T_W_B.so3()), (1 - f) * a.T_W_B.t() + f * b.T_W_B.t());
  return true;
}

struct CellRun {
  const io::EurocDataset& ds;
  const std::vector<io::StereoFrameRef>& frames;
  const FrontendBenchOptions& opt;
  bool stereo;
};

FrontendBenchCell RunCell(const CellRun& run, const std::string& frontend, const sim::DegradationSpec& spec) {
  FrontendBenchCell cell;
  cell.frontend = frontend;
  cell.degradation = spec.label;
  const auto& cams = run.ds.cameras();
  frontend::FrontendOptions fo = run.opt.config.frontend;
  fo.tracker = frontend;
  fo.stereo = fo.stereo && run.stereo;
  std::unique_ptr<frontend::Tracker> tracker;
  try {
    tracker = frontend::MakeTracker(fo, cams[0], fo.stereo ? &cams[1] : nullptr);
  } catch (const std::exception& e) {
    cell.error = fmt::format("cannot build front-end '{}': {}", frontend, e.what());
    return cell;
  }

  const double thr = run.opt.inlier_threshold_px;
  const bool has_gt = !run.ds.ground_truth().empty();
  cell.has_ground_truth = has_gt;
  Mat3 E_10 = Mat3::Zero();
  double focal1 = 0;
  if (fo.stereo) {
    E_10 = frontend::EssentialMatrix(cams[1].T_B_C.Inverse() * cams[0].T_B_C);
    focal1 = 0.5 * (cams[1].camera.intrinsics().fx + cams[1].camera.intrinsics().fy);
  }
  const double focal0 = 0.5 * (cams[0].camera.intrinsics().fx + cams[0].camera.intrinsics().fy);

  std::vector<double> ms, stereo_err, temporal_err;
  double n_feat = 0, n_temporal = 0, n_stereo = 0, n_stereo_in = 0, n_temporal_in = 0;
  double survived = 0, survivable = 0;
  std::unordered_map<FeatureId, int> track_len;
  std::unordered_map<FeatureId, Vec2> prev_xy;
  bool have_prev = false, prev_pose_ok = false;
  SE3 T_W_Cprev;
  Diagnostics diag;
  for (size_t i = 0; i < run.frames.size(); ++i) {
    const io::StereoFrameRef& ref = run.frames[i];
    cv::Mat left, right;
    if (!run.ds.LoadImages(ref, &left, &right, &diag) || left.empty()) {
      have_prev = false;  // no temporal pair across a gap
      continue;
    }
    left = sim::DegradeImage(left, spec, i, 0);
    if (fo.stereo) right = sim::DegradeImage(right, spec, i, 1);
    else right = cv::Mat();
    FeatureFrame ff;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      ff = tracker->Track(ref.t, left, right);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    } catch (const std::exception& e) {
      cell.error = fmt::format("front-end '{}' failed on frame {} (t={}): {}", frontend, i, ref.t, e.what());
      return cell;
    }
    ++cell.frames;
    n_feat += static_cast<double>(ff.features.size());

    SE3 T_W_B;
    const bool pose_ok = has_gt && GroundTruthAt(run.ds.ground_truth(), ref.t, &T_W_B);
    const SE3 T_W_C = pose_ok ? T_W_B * cams[0].T_B_C : SE3();
    Mat3 E_kkm1 = Mat3::Zero();
    bool gt_pair = false;
    if (pose_ok && prev_pose_ok && have_prev) {
      const SE3 T_Ck_Ckm1 = run.opt.gt_relative_perturbation * (T_W_C.Inverse() * T_W_Cprev);
      // Without translation the epipolar constraint is undefined: no test for this pair.
      if (T_Ck_Ckm1.t().norm() > 1e-4) {
        E_kkm1 = frontend::EssentialMatrix(T_Ck_Ckm1);
        gt_pair = true;
      }
    }

    std::unordered_map<FeatureId, Vec2> cur_xy;
    cur_xy.reserve(ff.features.size());
    for (const TrackedFeature& f : ff.features) {
      cur_xy[f.id] = f.xy0;
      int& len = track_len[f.id];
      len = std::max(len, f.track_length);
      if (f.track_length > 1) n_temporal += 1;
      if (f.has_right && fo.stereo) {
        n_stereo += 1;
        const double d = frontend::EpipolarDistancePx(f.xy0, f.xy1, E_10, focal1);
        stereo_err.push_back(d);
        if (d < thr) n_stereo_in += 1;
      }
      if (gt_pair) {
        const auto p = prev_xy.find(f.id);
        if (p != prev_xy.end()) {
          const double d = frontend::EpipolarDistancePx(p->second, f.xy0, E_kkm1, focal0);
          temporal_err.push_back(d);
          if (d < thr) n_temporal_in += 1;
        }
      }
    }
    if (have_prev) {
      survivable += static_cast<double>(prev_xy.size());
      for (const auto& kv : prev_xy) survived += cur_xy.count(kv.first) ? 1.0 : 0.0;
    }
    prev_xy = std::move(cur_xy);
    have_prev = true;
    prev_pose_ok = pose_ok;
    T_W_Cprev = T_W_C;
  }
  if (cell.frames == 0) {
    cell.error = "no readable frame";
    return cell;
  }
  const double nf = cell.frames;
  cell.features_per_frame = n_feat / nf;
  cell.temporal_matches_per_frame = n_temporal / nf;
  cell.stereo_matches_per_frame = n_stereo / nf;
  cell.stereo_inlier_ratio = Ratio(n_stereo_in, n_stereo);
  cell.stereo_epipolar_median_px = Quantile(stereo_err, 0.5);
  cell.stereo_epipolar_p90_px = Quantile(stereo_err, 0.9);
  cell.temporal_checked = static_cast<int>(temporal_err.size());
  cell.temporal_inlier_ratio = Ratio(n_temporal_in, static_cast<double>(temporal_err.size()));
  cell.temporal_epipolar_median_px = Quantile(temporal_err, 0.5);
  cell.temporal_epipolar_p90_px = Quantile(temporal_err, 0.9);
  cell.repeatability = Ratio(survived, survivable);
  std::vector<double> lengths;
  lengths.reserve(track_len.size());
  const auto& edges = TrackLengthBinEdges();
  cell.track_length_histogram.assign(edges.size() + 1, 0);
  for (const auto& kv : track_len) {
    lengths.push_back(kv.second);
    const size_t bin = std::lower_bound(edges.begin(), edges.end(), kv.second) - edges.begin();
    ++cell.track_length_histogram[bin];
  }
  cell.num_tracks = static_cast<int>(lengths.size());
  cell.track_length_median = Quantile(lengths, 0.5);
  cell.track_length_p90 = Quantile(lengths, 0.9);
  cell.ms_median = Quantile(ms, 0.5);
  cell.ms_p90 = Quantile(ms, 0.9);
  double sum = 0;
  for (double v : ms) sum += v;
  cell.ms_mean = ms.empty() ? 0 : sum / static_cast<double>(ms.size());
  return cell;
}

void RunCellVio(const FrontendBenchOptions& opt, const io::EurocDataset& ds, const sim::DegradationSpec& spec,
                size_t degradation_index, FrontendBenchCell* cell) {
  cell->vio_run = true;
  try {
    SystemConfig cfg = opt.config;
    cfg.frontend.tracker = cell->frontend;
    DegradedFrameSource source(opt.dataset_dir, spec);
    RunOptions ro;
    ro.deterministic = true;
    ro.max_frames = opt.max_frames;
    if (!opt.vio_out_dir.empty())
      ro.out_dir = (fs::path(opt.vio_out_dir) / fmt::format("{}__d{}", cell->frontend, degradation_index)).string();
    const RunResult r = RunVio(source, cfg, ro);
    const eval::AteResult ate = eval::ComputeAte(r.trajectory, io::ToTrajectory(ds.ground_truth()), eval::EvalOptions{});
    cell->vio_ate_rmse_m = ate.stats.rmse;
    cell->vio_poses = ate.stats.count;
  } catch (const std::exception& e) {
    cell->vio_error = e.what();
  }
}

std::string Num(double v, int decimals) { return fmt::format("{:.{}f}", v, decimals); }

// ---- bar charts ----

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const std::vector<cv::Scalar>& Palette() {  // BGR
  static const std::vector<cv::Scalar> p = {{200, 90, 20},  {40, 40, 210},  {40, 160, 40},  {0, 140, 240},
                                            {160, 60, 160}, {140, 140, 0}, {90, 90, 90},   {180, 120, 220}};
  return p;
}

// Splits a label at commas into lines no wider than max_px.
std::vector<std::string> WrapLabel(const std::string& s, int max_px, double scale) {
  std::vector<std::string> lines;
  std::string cur;
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t c = std::min(s.find(',', pos), s.size());
    const std::string part = s.substr(pos, c - pos) + (c < s.size() ? "," : "");
    pos = c + 1;
    int base = 0;
    if (!cur.empty() && cv::getTextSize(cur + part, kFont, scale, 1, &base).width > max_px) {
      lines.push_back(cur);
      cur.clear();
    }
    cur += part;
  }
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}

// values[f][d]: front-end f, degradation d; NaN = missing (failed cell).
void DrawBarChart(const std::string& path, const std::string& title, const std::string& ylabel,
                  const std::vector<std::string>& series, const std::vector<std::string>& groups,
                  const std::vector<std::vector<double>>& values) {
  const int group_w = std::max(140, 40 * static_cast<int>(series.size()) + 40);
  const int left = 90, right = 200, top = 60, bottom = 110, plot_h = 380;
  const int width = left + right + group_w * static_cast<int>(std::max<size_t>(1, groups.size()));
  const int height = top + plot_h + bottom;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double hi = 0;
  for (const auto& row : values)
    for (double v : row)
      if (std::isfinite(v)) hi = std::max(hi, v);
  if (!(hi > 0)) hi = 1;
  const std::vector<double> ticks = eval::NiceTicks(0.0, hi * 1.08, 6);
  const double ymax = std::max(hi * 1.08, ticks.empty() ? hi : ticks.back());
  const cv::Rect plot(left, top, group_w * static_cast<int>(std::max<size_t>(1, groups.size())), plot_h);
  auto ypix = [&](double v) { return static_cast<int>(std::lround(plot.y + plot.height - v / ymax * plot.height)); };
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  for (double t : ticks) {
    const int y = ypix(t);
    cv::line(img, {plot.x, y}, {plot.x + plot.width, y}, kGrid, 1);
    const std::string s = fmt::format("{:.{}f}", t, decimals);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, 0.45, 1, &base);
    cv::putText(img, s, {plot.x - sz.width - 6, y + sz.height / 2}, kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
  const int bar_w = std::max(8, (group_w - 30) / std::max<int>(1, static_cast<int>(series.size())));
  for (size_t d = 0; d < groups.size(); ++d) {
    const int gx = plot.x + static_cast<int>(d) * group_w + 15;
    for (size_t f = 0; f < series.size(); ++f) {
      const int x0 = gx + static_cast<int>(f) * bar_w;
      const double v = d < values[f].size() ? values[f][d] : std::numeric_limits<double>::quiet_NaN();
      if (!std::isfinite(v)) {
        cv::putText(img, "x", {x0 + bar_w / 2 - 4, plot.y + plot.height - 4}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
        continue;
      }
      cv::rectangle(img, cv::Point(x0 + 1, ypix(v)), cv::Point(x0 + bar_w - 2, plot.y + plot.height),
                    Palette()[f % Palette().size()], cv::FILLED);
    }
    const auto lines = WrapLabel(groups[d], group_w - 8, 0.4);
    for (size_t l = 0; l < lines.size() && l < 5; ++l) {
      int base = 0;
      const cv::Size sz = cv::getTextSize(lines[l], kFont, 0.4, 1, &base);
      cv::putText(img, lines[l],
                  {plot.x + static_cast<int>(d) * group_w + group_w / 2 - sz.width / 2,
                   plot.y + plot.height + 20 + 16 * static_cast<int>(l)},
                  kFont, 0.4, kBlack, 1, cv::LINE_AA);
    }
  }
  cv::rectangle(img, plot, kBlack, 1);
  int base = 0;
  const cv::Size tsz = cv::getTextSize(title, kFont, 0.6, 1, &base);
  cv::putText(img, title, {plot.x + plot.width / 2 - tsz.width / 2, 30}, kFont, 0.6, kBlack, 1, cv::LINE_AA);
  cv::putText(img, ylabel, {10, top - 10}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
  for (size_t f = 0; f < series.size(); ++f) {  // legend right of the plot
    const int y = top + 20 + 24 * static_cast<int>(f);
    cv::rectangle(img, cv::Point(plot.x + plot.width + 15, y - 12), cv::Point(plot.x + plot.width + 35, y + 2),
                  Palette()[f % Palette().size()], cv::FILLED);
    cv::putText(img, series[f], {plot.x + plot.width + 42, y}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw DataError(path + ": PNG encoding failed");
  WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace

const std::vector<int>& TrackLengthBinEdges() {
  static const std::vector<int> edges = {1, 2, 3, 5, 10, 20, 50};
  return edges;
}

std::string FrontendBenchOptions::Check() const {
  if (dataset_dir.empty()) return "dataset: empty path";
  if (frontends.empty()) return "frontends: none given";
  for (const auto& f : frontends)
    if (f.empty()) return "frontends: empty name";
  if (!(inlier_threshold_px > 0)) return fmt::format("inlier_threshold_px={}: must be > 0", inlier_threshold_px);
  if (max_frames == 0 || max_frames < -1) return fmt::format("max_frames={}: must be -1 (all) or > 0", max_frames);
  for (const auto& d : degradations)
    if (const std::string e = d.Check(); !e.empty()) return fmt::format("degradation '{}': {}", d.label, e);
  return config.Check();
}

const FrontendBenchCell* FrontendBenchReport::Find(const std::string& frontend, const std::string& degradation) const {
  for (const auto& c : cells)
    if (c.frontend == frontend && c.degradation == degradation) return &c;
  return nullptr;
}

FrontendBenchReport RunFrontendBench(const FrontendBenchOptions& options) {
  if (const std::string e = options.Check(); !e.empty()) throw ConfigError("dkvins_bench_frontend: " + e);
  const io::EurocDataset ds = OpenImageDataset(options.dataset_dir);  // EuRoC, TUM-VI or UZH-FPV folder
  std::vector<io::StereoFrameRef> frames = ds.frames();
  if (options.max_frames > 0 && static_cast<int>(frames.size()) > options.max_frames)
    frames.resize(static_cast<size_t>(options.max_frames));
  if (frames.empty()) throw DataError(options.dataset_dir + ": no image frames");

  std::vector<sim::DegradationSpec> specs;
  specs.push_back(sim::DegradationSpec{});  // clean
  for (const auto& d : options.degradations)
    if (!d.IsClean() || d.label != "clean") specs.push_back(d);

  FrontendBenchReport rep;
  rep.dataset = options.dataset_dir;
  rep.num_frames = static_cast<int>(frames.size());
  rep.stereo = ds.is_stereo() && options.config.frontend.stereo;
  rep.has_ground_truth = !ds.ground_truth().empty();
  rep.inlier_threshold_px = options.inlier_threshold_px;
  rep.frontends = options.frontends;
  for (const auto& s : specs) rep.degradations.push_back(s.label);

  const CellRun run{ds, frames, options, rep.stereo};
  for (const std::string& fe : options.frontends)
    for (size_t d = 0; d < specs.size(); ++d) {
      spdlog::info("dkvins_bench_frontend: {} / {}", fe, specs[d].label);
      FrontendBenchCell cell = RunCell(run, fe, specs[d]);
      if (cell.error.empty() && options.run_vio && rep.has_ground_truth) RunCellVio(options, ds, specs[d], d, &cell);
      if (!cell.error.empty()) spdlog::warn("dkvins_bench_frontend: {}", cell.error);
      rep.cells.push_back(std::move(cell));
    }
  return rep;
}

nlohmann::json ToJson(const FrontendBenchReport& r) {
  nlohmann::json j;
  j["dataset"] = r.dataset;
  j["num_frames"] = r.num_frames;
  j["stereo"] = r.stereo;
  j["has_ground_truth"] = r.has_ground_truth;
  j["inlier_threshold_px"] = r.inlier_threshold_px;
  j["frontends"] = r.frontends;
  j["degradations"] = r.degradations;
  j["track_length_bin_edges"] = TrackLengthBinEdges();
  j["cells"] = nlohmann::json::array();
  for (const auto& c : r.cells) {
    nlohmann::json k;
    k["frontend"] = c.frontend;
    k["degradation"] = c.degradation;
    if (!c.error.empty()) {
      k["error"] = c.error;
      j["cells"].push_back(k);
      continue;
    }
    k["frames"] = c.frames;
    k["features_per_frame"] = c.features_per_frame;
    k["temporal_matches_per_frame"] = c.temporal_matches_per_frame;
    k["stereo_matches_per_frame"] = c.stereo_matches_per_frame;
    k["stereo_inlier_ratio"] = c.stereo_inlier_ratio;
    k["stereo_epipolar_px"] = {{"median", c.stereo_epipolar_median_px}, {"p90", c.stereo_epipolar_p90_px}};
    if (c.has_ground_truth) {
      k["temporal_inlier_ratio_gt"] = c.temporal_inlier_ratio;
      k["temporal_checked"] = c.temporal_checked;
      k["temporal_epipolar_gt_px"] = {{"median", c.temporal_epipolar_median_px}, {"p90", c.temporal_epipolar_p90_px}};
    }
    k["repeatability"] = c.repeatability;
    k["track_length"] = {{"median", c.track_length_median},
                         {"p90", c.track_length_p90},
                         {"tracks", c.num_tracks},
                         {"histogram", c.track_length_histogram}};
    k["ms_per_frame"] = {{"median", c.ms_median}, {"p90", c.ms_p90}, {"mean", c.ms_mean}};
    if (c.vio_run) {
      if (c.vio_error.empty())
        k["vio"] = {{"ate_rmse_m", c.vio_ate_rmse_m}, {"poses", c.vio_poses}};
      else
        k["vio"] = {{"error", c.vio_error}};
    }
    j["cells"].push_back(k);
  }
  return j;
}

std::string ToMarkdown(const FrontendBenchReport& r) {
  std::string s = fmt::format("# Front-end benchmark\n\nDataset `{}`: {} frames, {}, ground truth: {}. Inlier "
                              "threshold {} px.\n\n",
                              r.dataset, r.num_frames, r.stereo ? "stereo" : "mono", r.has_ground_truth ? "yes" : "no",
                              r.inlier_threshold_px);
  s += "| front-end | degradation | features/frame | temporal matches/frame | stereo matches/frame | stereo inliers "
       "| stereo epi. px (med/p90) | GT temporal inliers | GT temporal epi. px (med/p90) | repeatability | track "
       "len (med/p90) | ms/frame (med/p90) |";
  const bool vio = std::any_of(r.cells.begin(), r.cells.end(), [](const auto& c) { return c.vio_run; });
  s += vio ? " VIO ATE m |\n" : "\n";
  s += "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|";
  s += vio ? "---:|\n" : "\n";
  std::string errors;
  for (const auto& c : r.cells) {
    if (!c.error.empty()) {
      s += fmt::format("| {} | `{}` | error |  |  |  |  |  |  |  |  |  |{}\n", c.frontend, c.degradation, vio ? "  |" : "");
      // One line per front-end and message (an unbuilt tracker fails the same way everywhere).
      const std::string line = fmt::format("- {}: {}\n", c.frontend, c.error);
      if (errors.find(line) == std::string::npos) errors += line;
      continue;
    }
    s += fmt::format("| {} | `{}` | {} | {} | {} | {} | {} / {} | {} | {} | {} | {} / {} | {} / {} |", c.frontend,
                     c.degradation, Num(c.features_per_frame, 1), Num(c.temporal_matches_per_frame, 1),
                     Num(c.stereo_matches_per_frame, 1), Num(c.stereo_inlier_ratio, 3),
                     Num(c.stereo_epipolar_median_px, 3), Num(c.stereo_epipolar_p90_px, 3),
                     c.has_ground_truth ? Num(c.temporal_inlier_ratio, 3) : "n/a",
                     c.has_ground_truth
                         ? Num(c.temporal_epipolar_median_px, 3) + " / " + Num(c.temporal_epipolar_p90_px, 3)
                         : "n/a",
                     Num(c.repeatability, 3), Num(c.track_length_median, 1), Num(c.track_length_p90, 1),
                     Num(c.ms_median, 2), Num(c.ms_p90, 2));
    if (vio) {
      if (!c.vio_run) s += "  |";
      else if (c.vio_error.empty()) s += fmt::format(" {} |", Num(c.vio_ate_rmse_m, 3));
      else {
        s += " failed |";
        errors += fmt::format("- VIO {} / `{}`: {}\n", c.frontend, c.degradation, c.vio_error);
      }
    }
    s += "\n";
  }
  s += "\n## Track length histogram (tracks per final length)\n\n| front-end | degradation |";
  const auto& e = TrackLengthBinEdges();
  std::string sep = "|---|---|";
  int lo = 1;
  for (int hi : e) {
    s += lo == hi ? fmt::format(" {} |", hi) : fmt::format(" {}-{} |", lo, hi);
    sep += "---:|";
    lo = hi + 1;
  }
  s += fmt::format(" >{} |\n", e.back()) + sep + "---:|\n";
  for (const auto& c : r.cells) {
    if (!c.error.empty()) continue;
    s += fmt::format("| {} | `{}` |", c.frontend, c.degradation);
    for (int n : c.track_length_histogram) s += fmt::format(" {} |", n);
    s += "\n";
  }
  if (!errors.empty()) s += "\n## Errors\n\n" + errors;
  s += "\nDefinitions: temporal match = feature with track length > 1; stereo inliers = fraction of stereo matches "
       "with epipolar distance below the threshold under the calibration; GT temporal inliers = fraction of matches "
       "k-1 -> k within the threshold of the epipolar line of the ground-truth relative pose; repeatability = "
       "fraction of frame-(k-1) features still tracked in frame k; ms = time of Tracker::Track only.\n";
  return s;
}

std::vector<std::string> WriteFrontendBenchPlots(const std::string& dir, const FrontendBenchReport& r) {
  struct Metric {
    std::string file, title, ylabel;
    double FrontendBenchCell::*field;
    bool needs_gt, needs_vio;
  };
  const std::vector<Metric> metrics = {
      {"temporal_matches.png", "Temporal matches per frame", "matches", &FrontendBenchCell::temporal_matches_per_frame,
       false, false},
      {"stereo_matches.png", "Stereo matches per frame", "matches", &FrontendBenchCell::stereo_matches_per_frame, false,
       false},
      {"stereo_inliers.png", "Stereo inlier ratio (epipolar < threshold)", "ratio",
       &FrontendBenchCell::stereo_inlier_ratio, false, false},
      {"temporal_inliers_gt.png", "Temporal inlier ratio vs ground truth", "ratio",
       &FrontendBenchCell::temporal_inlier_ratio, true, false},
      {"ms_per_frame.png", "Tracking time per frame (median)", "ms", &FrontendBenchCell::ms_median, false, false},
      {"vio_ate.png", "VIO ATE RMSE", "m", &FrontendBenchCell::vio_ate_rmse_m, true, true},
  };
  const bool vio = std::any_of(r.cells.begin(), r.cells.end(), [](const auto& c) { return c.vio_run; });
  std::vector<std::string> written;
  for (const Metric& m : metrics) {
    if (m.needs_gt && !r.has_ground_truth) continue;
    if (m.needs_vio && !vio) continue;
    std::vector<std::vector<double>> values(r.frontends.size(),
                                            std::vector<double>(r.degradations.size(), std::nan("")));
    for (size_t f = 0; f < r.frontends.size(); ++f)
      for (size_t d = 0; d < r.degradations.size(); ++d) {
        const FrontendBenchCell* c = r.Find(r.frontends[f], r.degradations[d]);
        if (!c || !c->error.empty() || (m.needs_vio && (!c->vio_run || !c->vio_error.empty()))) continue;
        values[f][d] = c->*m.field;
      }
    DrawBarChart((fs::path(dir) / m.file).string(), m.title, m.ylabel, r.frontends, r.degradations, values);
    written.push_back(m.file);
  }
  return written;
}

void WriteFrontendBenchReport(const std::string& out_dir, const FrontendBenchReport& report) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw DataError(fmt::format("{}: cannot create: {}", out_dir, ec.message()));
  const std::vector<std::string> plots = WriteFrontendBenchPlots(out_dir, report);
  std::string md = ToMarkdown(report);
  md += "\n## Plots\n\n";
  for (const auto& p : plots) md += fmt::format("![{}]({})\n", p, p);
  WriteFileAtomically((fs::path(out_dir) / "report.md").string(), md);
  nlohmann::json j = ToJson(report);
  j["plots"] = plots;
  WriteFileAtomically((fs::path(out_dir) / "report.json").string(), j.dump(2) + "\n");
}

DegradedFrameSource::DegradedFrameSource(const std::string& dir, sim::DegradationSpec spec)
    : inner_(dir), spec_(std::move(spec)) {}

bool DegradedFrameSource::Next(FrameInput* out) {
  if (!inner_.Next(out)) return false;
  if (out->has_images && !out->skip) {
    out->left = sim::DegradeImage(out->left, spec_, index_, 0);
    out->right = sim::DegradeImage(out->right, spec_, index_, 1);
  }
  ++index_;
  return true;
}

}  // namespace dkvins::bench
