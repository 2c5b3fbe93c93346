// dkvins bench-frontend: features, matches, inliers, track lengths, repeatability and time per
// front-end, clean and under synthetic degradations (optionally VIO ATE), as report.md,
// report.json and PNG bar charts.
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "command_registry.h"
#include "core/error.h"
#include "pipeline/frontend_bench.h"
#include "sim/image_degradation.h"

namespace dkvins::app {
namespace {

struct BenchArgs {
  std::string dataset, frontends = "klt", config, out;
  std::vector<std::string> degrade;
  bool vio = false;
  int max_frames = -1;
  double threshold = 1.0;
};

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t c = std::min(s.find(',', pos), s.size());
    std::string item = s.substr(pos, c - pos);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (!item.empty()) out.push_back(item);
    pos = c + 1;
  }
  return out;
}

int Run(const BenchArgs& a) {
  pipeline::FrontendBenchOptions o;
  o.dataset_dir = a.dataset;
  o.frontends = SplitCommas(a.frontends);
  // Parsed here (sim) rather than in the pipeline library: each --degrade holds one or more
  // ';'-separated specs.
  for (const std::string& d : a.degrade)
    for (auto& spec : sim::ParseDegradationList(d)) o.degradations.push_back(std::move(spec));
  if (!a.config.empty()) o.config = pipeline::SystemConfig::LoadFile(a.config);
  o.max_frames = a.max_frames;
  o.run_vio = a.vio;
  o.inlier_threshold_px = a.threshold;
  if (a.vio) o.vio_out_dir = (std::filesystem::path(a.out) / "vio").string();
  const pipeline::FrontendBenchReport r = pipeline::RunFrontendBench(o);
  pipeline::WriteFrontendBenchReport(a.out, r);
  int failed = 0;
  for (const auto& c : r.cells) {
    if (!c.error.empty()) {
      ++failed;
      std::cout << fmt::format("{:<8} {:<32} error: {}\n", c.frontend, c.degradation, c.error);
      continue;
    }
    std::cout << fmt::format("{:<8} {:<32} feat {:6.1f} temporal {:6.1f} stereo {:6.1f} inl {:.3f}", c.frontend,
                             c.degradation, c.features_per_frame, c.temporal_matches_per_frame,
                             c.stereo_matches_per_frame, c.stereo_inlier_ratio);
    if (c.has_ground_truth) std::cout << fmt::format(" gt-inl {:.3f}", c.temporal_inlier_ratio);
    std::cout << fmt::format(" ms {:.2f}", c.ms_median);
    if (c.vio_run)
      std::cout << (c.vio_error.empty() ? fmt::format(" ATE {:.3f} m", c.vio_ate_rmse_m) : " VIO failed");
    std::cout << "\n";
  }
  std::cout << fmt::format("{} frames, {} cell(s), {} failed; report in {}\n", r.num_frames, r.cells.size(), failed,
                           a.out);
  return 0;  // failed front-ends are reported, not fatal
}

CommandRegistrar reg("bench-frontend", [](CLI::App& app) -> std::function<int()> {
  auto a = std::make_shared<BenchArgs>();
  auto* sub = app.add_subcommand("bench-frontend", "Benchmark front-ends (trackers) clean and under image degradations");
  sub->add_option("--dataset", a->dataset, "EuRoC ASL folder (real or from `dkvins sim`)")->required();
  sub->add_option("--frontends", a->frontends, "comma-separated tracker names (klt,orb,sift,akaze,xfeat,aliked,disk)")
      ->capture_default_str();
  sub->add_option("--degrade", a->degrade,
                  "degradation spec(s), ';'-separated, repeatable: blur=L,angle=A,gamma=G,gain=g,shot=k,read=r,noise=S,"
                  "seed=N (clean is always run)");
  sub->add_option("--config", a->config, "base YAML config (frontend options; tracker is overridden)");
  sub->add_flag("--vio", a->vio, "also run VIO per front-end and degradation and report the ATE (needs ground truth)");
  sub->add_option("--max-frames", a->max_frames, "use the first N stereo frames (-1: all)")->capture_default_str();
  sub->add_option("--threshold", a->threshold, "inlier threshold in px (epipolar distance)")->capture_default_str();
  sub->add_option("--out", a->out, "output folder (report.md, report.json, *.png)")->required();
  return [a] { return Run(*a); };
});

}  // namespace
}  // namespace dkvins::app
