// dkvins_bench_frontend: features, matches, inliers, track lengths, repeatability and time per
// front-end, clean and under synthetic degradations (optionally VIO ATE), as report.md,
// report.json and PNG bar charts (docs/bench_frontend.md).
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "core/heap_tuning.h"
#include "frontend_bench.h"
#include "io/text_fields.h"
#include "sim/image_degradation.h"

namespace dkvins::bench {
namespace {

struct BenchArgs {
  std::string dataset, frontends = "klt", config, out;
  std::vector<std::string> degrade;
  bool vio = false;
  int max_frames = -1;
  double threshold = 1.0;
};

// "klt, orb,,sift" -> {klt, orb, sift}: the io readers' comma split, fields trimmed, empty ones dropped.
std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  for (std::string& f : io::text::SplitComma(s))
    if (!f.empty()) out.push_back(std::move(f));
  return out;
}

int Run(const BenchArgs& a) {
  FrontendBenchOptions o;
  o.dataset_dir = a.dataset;
  o.frontends = SplitCommas(a.frontends);
  for (const std::string& d : a.degrade)  // each --degrade holds one or more ';'-separated specs
    for (auto& spec : sim::ParseDegradationList(d)) o.degradations.push_back(std::move(spec));
  if (!a.config.empty()) o.config = pipeline::SystemConfig::LoadFile(a.config);
  o.max_frames = a.max_frames;
  o.run_vio = a.vio;
  o.inlier_threshold_px = a.threshold;
  if (a.vio) o.vio_out_dir = (std::filesystem::path(a.out) / "vio").string();
  const FrontendBenchReport r = RunFrontendBench(o);
  WriteFrontendBenchReport(a.out, r);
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

int Main(int argc, char** argv) {
  BenchArgs a;
  CLI::App app{"Benchmark front-ends (trackers) clean and under image degradations", "dkvins_bench_frontend"};
  app.add_option("--dataset", a.dataset, "EuRoC ASL folder (real or from `dkvins sim`)")->required();
  app.add_option("--frontends", a.frontends, "comma-separated tracker names (klt,orb,sift,akaze,xfeat,aliked,disk)")
      ->capture_default_str();
  app.add_option("--degrade", a.degrade,
                 "degradation spec(s), ';'-separated, repeatable: blur=L,angle=A,gamma=G,gain=g,shot=k,read=r,noise=S,"
                 "seed=N (clean is always run)");
  app.add_option("--config", a.config, "base YAML config (frontend options; tracker is overridden)");
  app.add_flag("--vio", a.vio, "also run VIO per front-end and degradation and report the ATE (needs ground truth)");
  app.add_option("--max-frames", a.max_frames, "use the first N stereo frames (-1: all)")->capture_default_str();
  app.add_option("--threshold", a.threshold, "inlier threshold in px (epipolar distance)")->capture_default_str();
  app.add_option("--out", a.out, "output folder (report.md, report.json, *.png)")->required();
  CLI11_PARSE(app, argc, argv);
  return Run(a);
}

}  // namespace
}  // namespace dkvins::bench

int main(int argc, char** argv) {
  dkvins::KeepFreedMemoryInHeap();  // as the dkvins CLI: the same allocator behaviour as a real run
  try {
    return dkvins::bench::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "dkvins_bench_frontend: " << e.what() << "\n";
    return 2;
  }
}
