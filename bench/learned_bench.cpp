// Speed and memory of the learned front-end (issues 4 and 5): ms per 752x480 image for each
// extractor network (LearnedExtractor, budget 512, median of --repeat runs after warm-up), NN
// matching of 512 x 512 descriptors (64 and 128 dims), LighterGlue on 512 x 512 real XFeat
// keypoints of stereo and temporal pairs with and without adaptive depth/width, and the peak RSS
// of this process.
//   dkvins_bench_learned [--models DIR] [--threads N] [--repeat N] [--nets xfeat,aliked-t16,...]
//                        [--jit-optimize]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <random>
#include <sstream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/sample_stats.h"
#include "frontend/learned_extractor.h"
#include "frontend/lightglue_matcher.h"
#include "frontend/nn_matcher.h"
#include "learned/torch_model.h"

namespace fs = std::filesystem;
using namespace dkvins;

namespace {

template <typename F>
double MedianMs(int repeat, int warmup, F&& f) {
  for (int i = 0; i < warmup; ++i) f();
  std::vector<double> t;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return Median(t);
}

frontend::ExtractedFeatures RandomUnit(int n, int d, std::mt19937& rng) {
  frontend::ExtractedFeatures f;
  f.descriptors = cv::Mat(n, d, CV_32F);
  cv::randn(f.descriptors, 0, 1);
  for (int i = 0; i < n; ++i) {
    f.descriptors.row(i) /= cv::norm(f.descriptors.row(i));
    f.keypoints.emplace_back(cv::Point2f(float(rng() % 752), float(rng() % 480)), 8.f);
  }
  f.image_size = {752, 480};
  return f;
}

std::vector<fs::path> SortedImages(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

cv::Mat FirstImage(const fs::path& dir) {
  const auto files = SortedImages(dir);
  return files.empty() ? cv::Mat() : cv::imread(files.front().string(), cv::IMREAD_GRAYSCALE);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("dkvins learned front-end benchmark");
  std::string models = std::string(DKVINS_BINARY_DIR) + "/models";
  std::string data = std::string(DKVINS_SOURCE_DIR) + "/../shared/data/euroc_v101_micro/mav0";
  std::string nets = "xfeat,aliked-t16,aliked-n16,aliked-n32,disk-random";
  int threads = 2, repeat = 10;
  bool jit_optimize = false;
  app.add_option("--models", models, "folder of exported .pt models");
  app.add_option("--data", data, "EuRoC mav0 folder (first cam0/cam1 images are used)");
  app.add_option("--nets", nets, "comma-separated extractor models (file stems)");
  app.add_option("--threads", threads, "LibTorch intra-op threads");
  app.add_option("--repeat", repeat, "timed runs per measurement (median)");
  app.add_flag("--jit-optimize", jit_optimize, "enable the TorchScript profiling executor");
  CLI11_PARSE(app, argc, argv);

  learned::TorchModelOptions mo;
  mo.threads = threads;
  mo.jit_optimize = jit_optimize;
  const cv::Mat left = FirstImage(fs::path(data) / "cam0" / "data");
  const cv::Mat right = FirstImage(fs::path(data) / "cam1" / "data");
  if (left.empty() || right.empty()) {
    std::cerr << "no images under " << data << "\n";
    return 2;
  }
  std::cout << fmt::format("threads {} (LibTorch reports {}), repeat {}, jit_optimize {}, image {}x{}\n", threads,
                           [&] { learned::SetTorchThreads(threads); return learned::TorchThreads(); }(), repeat,
                           jit_optimize, left.cols, left.rows);
  std::stringstream ss(nets);
  std::string net;
  while (std::getline(ss, net, ',')) {
    const fs::path p = fs::path(models) / (net + ".pt");
    if (!fs::exists(p)) {
      std::cout << fmt::format("{:<14} SKIPPED: absent ({})\n", net, p.string()) << std::flush;
      continue;
    }
    frontend::LearnedExtractor ex(std::make_shared<const learned::KeypointModel>(p.string(), mo), frontend::LearnedExtractorOptions{});
    frontend::ExtractedFeatures f;
    const double ms = MedianMs(repeat, 2, [&] { f = ex.Extract(left, 512); });
    std::cout << fmt::format("{:<14} {:8.1f} ms / image  ({} keypoints, {} dims)  peak RSS {:.0f} MiB\n", net, ms,
                             f.size(), f.descriptors.cols, PeakRssMiB());
  }
  std::mt19937 rng(1);
  for (int d : {64, 128}) {
    const auto a = RandomUnit(512, d, rng), b = RandomUnit(512, d, rng);
    frontend::NnMatcher nn({});
    size_t n = 0;
    const double ms = MedianMs(std::max(repeat, 20), 3, [&] { n = nn.Match(a, b).size(); });
    std::cout << fmt::format("nn 512x512 d={:<4} {:8.2f} ms  ({} mutual matches)\n", d, ms, n) << std::flush;
  }
  // LighterGlue on real XFeat features: stereo pairs (cam0_k, cam1_k) and temporal pairs
  // (cam0_k, cam0_k+1) of every 10th frame; per mode the median over pairs of each pair's median.
  const fs::path lg = fs::path(models) / "lighterglue-xfeat.pt";
  const fs::path xf = fs::path(models) / "xfeat.pt";
  const auto cam0 = SortedImages(fs::path(data) / "cam0" / "data");
  const auto cam1 = SortedImages(fs::path(data) / "cam1" / "data");
  if (fs::exists(lg) && fs::exists(xf) && cam0.size() > 1 && cam1.size() == cam0.size()) {
    frontend::LearnedExtractor ex(std::make_shared<const learned::KeypointModel>(xf.string(), mo), frontend::LearnedExtractorOptions{});
    auto features = [&](const fs::path& f) { return ex.Extract(cv::imread(f.string(), cv::IMREAD_GRAYSCALE), 512); };
    std::vector<std::pair<frontend::ExtractedFeatures, frontend::ExtractedFeatures>> stereo, temporal;
    for (size_t k = 0; k + 1 < cam0.size(); k += 10) {
      const frontend::ExtractedFeatures a = features(cam0[k]);
      stereo.emplace_back(a, features(cam1[k]));
      temporal.emplace_back(a, features(cam0[k + 1]));
    }
    auto model = std::make_shared<const learned::LightGlueModel>(lg.string(), mo);
    for (const auto* kind : {&stereo, &temporal}) {
      for (bool adaptive : {true, false}) {
        learned::LightGlueParams p;
        if (!adaptive) p.depth_confidence = p.width_confidence = -1;
        frontend::LightGlueMatcher m(model, p);
        std::vector<double> ms, matches, layers;
        for (const auto& [a, b] : *kind) {
          size_t n = 0;
          ms.push_back(MedianMs(std::max(1, repeat / 2), 1, [&] { n = m.Match(a, b).size(); }));
          matches.push_back(double(n));
          layers.push_back(m.last_layers_used());
        }
        std::cout << fmt::format("lighterglue 512x512 {:<8} {:<9} {:8.1f} ms  (median of {} pairs; {:.0f} matches, "
                                 "{:.0f} layers)\n",
                                 kind == &stereo ? "stereo" : "temporal", adaptive ? "adaptive" : "full", Median(ms),
                                 ms.size(), Median(matches), Median(layers))
                  << std::flush;
      }
    }
  } else {
    std::cout << "lighterglue SKIPPED: absent (" << lg.string() << " or " << xf.string() << " or images)\n";
  }
  for (const char* layout : {"lightglue-disk-random", "lightglue-aliked-random"}) {
    const fs::path p = fs::path(models) / (std::string(layout) + ".pt");
    if (!fs::exists(p)) continue;
    auto model = std::make_shared<const learned::LightGlueModel>(p.string(), mo);
    const auto a = RandomUnit(512, 128, rng), b = RandomUnit(512, 128, rng);
    for (bool adaptive : {true, false}) {
      learned::LightGlueParams pr;
      if (!adaptive) pr.depth_confidence = pr.width_confidence = -1;
      frontend::LightGlueMatcher m(model, pr);
      const double ms = MedianMs(std::max(3, repeat / 3), 1, [&] { m.Match(a, b); });
      std::cout << fmt::format("{} 512x512 {:<9} {:8.1f} ms ({} layers; random weights, random points)\n", layout,
                               adaptive ? "adaptive" : "full", ms, m.last_layers_used());
    }
  }
  std::cout << fmt::format("peak RSS {:.0f} MiB (whole process, all of the above)\n", PeakRssMiB()) << std::flush;
  return 0;
}
