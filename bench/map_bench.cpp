// dkvins_bench_map: speed of the Gaussian-splat rasterizer (forward, backward) and of the
// L1 + D-SSIM loss at the map's half-resolution EuRoC size, on a synthetic set of N random
// Gaussians in front of the camera; medians of --repeat runs, per thread count.
//   build/dkvins_bench_map [--gaussians 50000] [--repeat 10] [--threads 1,2] [--sh-degree 0]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "core/elapsed.h"
#include "map/photometric_loss.h"
#include "map/rasterizer.h"

using namespace dkvins;
using namespace dkvins::map;

namespace {

GaussianSet RandomScene(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  GaussianSet set;
  for (int i = 0; i < n; ++i) {
    const double z = 2.0 + 1.5 * (u(rng) + 1);
    set.gaussians.push_back(MakeGaussian(Vec3(0.9 * z * u(rng), 0.6 * z * u(rng), z), 0.004 * z * (1.5 + u(rng)),
                                         0.5 + 0.4 * u(rng), 0.5 + 0.5 * u(rng)));
  }
  return set;
}

template <typename F>
double MedianMs(int repeat, const F& f) {
  std::vector<double> ms;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(MsSince(t0));
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int gaussians = 50000, repeat = 10;
  std::vector<int> threads = {1, 2};
  CLI::App app{"Gaussian-splat rasterizer and loss timings (376x240 grey)"};
  app.add_option("--gaussians", gaussians)->capture_default_str();
  app.add_option("--repeat", repeat)->capture_default_str();
  app.add_option("--threads", threads)->delimiter(',');
  int sh_degree = 0;  // > 0: random view-dependent bands (spherical_harmonics.h)
  app.add_option("--sh-degree", sh_degree)->check(CLI::Range(0, 3))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  GaussianSet set = RandomScene(gaussians, 1);
  set.sh_degree = sh_degree;
  for (size_t i = 0; i < set.size(); ++i) {
    set.gaussians[i].sh_rest.resize(set.RestStride());
    for (size_t k = 0; k < set.gaussians[i].sh_rest.size(); ++k) set.gaussians[i].sh_rest[k] = 0.05 * std::sin(double(i + k));
  }
  View view;
  view.pinhole = {229.0, 229.0, 187.5, 119.5, 376, 240};
  const Image target(376, 240, 1, 0.5);
  fmt::print("{:>9} {:>7} {:>12} {:>12} {:>17} {:>10} {:>14} {:>24} {:>24} {:>24}\n", "gaussians", "threads", "forward_ms", "backward_ms",
             "backward_pose_ms", "loss_ms", "list_entries", "image_sum", "grad_sum", "pose_grad_sum");
  for (int t : threads) {
    RasterOptions o;
    o.threads = t;
    RenderResult r;
    const double fwd = MedianMs(repeat, [&] { r = Render(set, view, o); });
    Image grad;
    const double loss = MedianMs(repeat, [&] { PhotometricLoss(r.image, target, LossOptions{}, &grad); });
    const double bwd = MedianMs(repeat, [&] { RenderBackward(set, view, o, r, grad); });
    // With the camera pose gradient (pose refinement in training, the held-out pose fit).
    const double bwd_pose = MedianMs(repeat, [&] { RenderBackward(set, view, o, r, grad, true); });
    // Checksums of the image and the gradients: identical across thread counts and across
    // rasterizer changes that keep its arithmetic.
    const RenderGradients g = RenderBackward(set, view, o, r, grad, true);
    double image_sum = 0, grad_sum = 0;
    for (double v : r.image.data) image_sum += v;
    for (const GaussianGrad& p : g.params)
      for (double v : p) grad_sum += v;
    fmt::print("{:>9} {:>7} {:>12.1f} {:>12.1f} {:>17.1f} {:>10.1f} {:>14} {:>24.17g} {:>24.17g} {:>24.17g}\n", gaussians,
               t, fwd, bwd, bwd_pose, loss, r.list.size(), image_sum, grad_sum, g.pose.sum());
  }
  return 0;
}
