// dkvins_map_diagnose: what limits the Gaussian-splat map's PSNR on a simulated sequence
// (issue 21). For a few frames (ground-truth poses, rectified left image at --scale) it prints
//   * the representation ceiling: PSNR of the image against itself blurred by a Gaussian of
//     sigma px (a splat map cannot be sharper than its smallest splats plus the 0.3 px^2 dilation);
//   * SGBM's depth error against the simulator's true depth (the seeds' geometry);
//   * the seeds alone rendered at their own frame and at a frame --gap frames later, seeded from
//     the true depth and from SGBM at grid steps 1..3 (how much is geometry, how much blending).
//   build/dkvins_map_diagnose --dataset SIM --scene-seed 1 [--frames 4] [--gap 2] [--scale 0.5]
#include <cmath>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/sample_stats.h"
#include "io/euroc_dataset.h"
#include "io/trajectory_io.h"
#include "map/depth_render.h"
#include "map/photometric_loss.h"
#include "map/rasterizer.h"
#include "map/seeding.h"
#include "map/stereo_rectify.h"
#include "sim/depth_truth.h"
#include "sim/scene.h"

using namespace dkvins;
using namespace dkvins::map;

namespace {

struct Frame {
  SE3 T_W_C;
  cv::Mat left, right;
  Image image;
  std::vector<double> depth;  // true
};

SE3 NearestPose(const Trajectory& gt, Timestamp t) {
  auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, Timestamp v) { return p.t < v; });
  if (it == gt.end()) --it;
  if (it != gt.begin() && t - (it - 1)->t < it->t - t) --it;
  return it->T_W_B;
}

Frame LoadFrame(const io::EurocDataset& ds, size_t i, const StereoRectifier& rect, const Trajectory& gt,
                const sim::Scene& scene) {
  Frame f;
  cv::Mat l, r;
  if (!ds.LoadImages(ds.frames()[i], &l, &r)) throw std::runtime_error("cannot load frame " + std::to_string(i));
  RectifyPair(rect, l, r, &f.left, &f.right);
  f.image = ImageFromMat(f.left);
  f.T_W_C = NearestPose(gt, ds.frames()[i].t) * rect.T_B_C;
  const Pinhole& k = rect.pinhole;
  f.depth = sim::TrueDepth(scene, {k.fx, k.fy, k.cx, k.cy, k.width, k.height}, f.T_W_C);
  return f;
}

View MakeView(const Pinhole& k, const SE3& T_W_C) {
  View v;
  v.pinhole = k;
  v.T_C_W = T_W_C.Inverse();
  return v;
}

RasterOptions g_raster;  // --dilation

double RenderPsnr(const GaussianSet& set, const Frame& f, const Pinhole& k) {
  Image out = Render(set, MakeView(k, f.T_W_C), g_raster).image;
  for (double& v : out.data) v = std::clamp(v, 0.0, 1.0);
  return Psnr(out, f.image);
}

// Seeds at the true depth on every grid_step-th pixel, sigma = sigma_px pixels' footprint.
GaussianSet TrueDepthSeeds(const Frame& f, const Pinhole& k, int step, double sigma_px, double opacity) {
  GaussianSet set;
  for (int y = 0; y < k.height; y += step)
    for (int x = 0; x < k.width; x += step) {
      const double z = f.depth[size_t(y) * k.width + x];
      if (!(z > 0)) continue;
      const Vec3 p_C((x - k.cx) / k.fx * z, (y - k.cy) / k.fy * z, z);
      set.gaussians.push_back(MakeGaussian(f.T_W_C * p_C, sigma_px * z / k.fx, opacity, f.image.at(0, y, x)));
    }
  return set;
}

// Photometric consistency of poses and true depth: view a's pixels moved into view b with the
// true depth and sampled there bilinearly; PSNR over the pixels that land inside b.
double WarpPsnr(const Frame& a, const Frame& b, const Pinhole& k) {
  const SE3 T_b_a = b.T_W_C.Inverse() * a.T_W_C;
  double se = 0;
  int n = 0;
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const double z = a.depth[size_t(y) * k.width + x];
      if (!(z > 0)) continue;
      const Vec3 p = T_b_a * Vec3((x - k.cx) / k.fx * z, (y - k.cy) / k.fy * z, z);
      const double u = k.fx * p.x() / p.z() + k.cx, v = k.fy * p.y() / p.z() + k.cy;
      if (!(u >= 0 && v >= 0 && u < k.width - 1 && v < k.height - 1)) continue;
      const int u0 = int(u), v0 = int(v);
      const double au = u - u0, av = v - v0;
      auto px = [&](int xx, int yy) { return b.image.at(0, yy, xx); };
      const double s = (1 - av) * ((1 - au) * px(u0, v0) + au * px(u0 + 1, v0)) +
                       av * ((1 - au) * px(u0, v0 + 1) + au * px(u0 + 1, v0 + 1));
      const double d = s - a.image.at(0, y, x);
      se += d * d;
      ++n;
    }
  return n > 0 ? 10 * std::log10(1.0 / (se / n)) : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dkvins_map_diagnose: PSNR limits of the splat map on a simulated sequence"};
  std::string dataset;
  unsigned scene_seed = 1;
  int frames = 4, gap = 2;
  double scale = 0.5;
  app.add_option("--dataset", dataset, "simulated EuRoC folder (dkvins sim)")->required();
  app.add_option("--scene-seed", scene_seed, "its dkvins sim --seed")->capture_default_str();
  app.add_option("--frames", frames, "frames to diagnose")->capture_default_str();
  app.add_option("--gap", gap, "the other view is this many frames later")->capture_default_str();
  app.add_option("--scale", scale, "image scale")->capture_default_str();
  app.add_option("--dilation", g_raster.dilation, "px^2 added to every splat's 2D covariance")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const io::EurocDataset ds = io::EurocDataset::Open(dataset);
  const StereoRectifier rect = MakeStereoRectifier(ds.cameras()[0], ds.cameras()[1], scale);
  const Trajectory gt = io::ToTrajectory(ds.ground_truth());
  const sim::Scene scene = sim::Scene::MakeRoom(scene_seed);
  const Pinhole& k = rect.pinhole;
  const size_t n = ds.frames().size();
  for (int fi = 0; fi < frames; ++fi) {
    const size_t i = n / 10 + (n * 8 / 10) * fi / std::max(1, frames - 1) - (fi == frames - 1 ? gap : 0);
    const Frame a = LoadFrame(ds, i, rect, gt, scene), b = LoadFrame(ds, i + gap, rect, gt, scene);
    fmt::print("frame {} (other view: {}, {:.3f} m away)\n", i, i + gap, (a.T_W_C.t() - b.T_W_C.t()).norm());
    std::string ceiling = "  ceiling, image vs blurred:";
    for (double s : {0.5, 0.75, 1.0, 1.5}) {
      cv::Mat blurred;
      cv::GaussianBlur(a.left, blurred, cv::Size(0, 0), s);
      ceiling += fmt::format(" sigma {} px {:.2f} dB;", s, Psnr(ImageFromMat(blurred), a.image));
    }
    fmt::print("{}\n", ceiling);
    fmt::print("  true depth + ground-truth poses, view moved into the other by bilinear warping: {:.2f} dB\n",
               WarpPsnr(a, b, k));
    SeedOptions so;
    const cv::Mat disp = StereoDisparity(a.left, a.right, so);
    std::vector<double> sgbm_depth(a.depth.size(), 0.0);
    for (int y = 0; y < k.height; ++y)
      for (int x = 0; x < k.width; ++x) {
        const float d = disp.at<float>(y, x);
        if (d >= so.min_disparity) sgbm_depth[size_t(y) * k.width + x] = k.fx * rect.baseline / d;
      }
    const DepthError de = CompareDepth(sgbm_depth, a.depth);
    fmt::print("  SGBM depth vs truth: median abs {:.3f} m, median rel {:.3f}, valid {:.2f} of the pixels\n",
               de.median_abs_m, de.median_rel, de.coverage);
    for (double sigma : {0.3, 0.5})
      for (double opacity : {0.9, 0.98}) {
        const GaussianSet s = TrueDepthSeeds(a, k, 1, sigma, opacity);
        fmt::print("  true-depth seeds, every pixel, sigma {} px, opacity {}: self {:.2f} dB, other view {:.2f} dB\n",
                   sigma, opacity, RenderPsnr(s, a, k), RenderPsnr(s, b, k));
      }
    for (int step : {1, 2, 3}) {
      SeedOptions o = so;
      o.grid_step = step;
      SeedInput in;
      in.disparity = &disp;
      in.image = &a.image;
      in.pinhole = k;
      in.baseline = rect.baseline;
      in.T_W_C = a.T_W_C;
      GaussianSet s;
      s.gaussians = SeedFromStereo(in, o);
      const DepthError sd = CompareDepth(RenderDepth(s, MakeView(k, a.T_W_C), RasterOptions{}), a.depth);
      fmt::print("  SGBM seeds, grid {}: {} seeds, self {:.2f} dB, other view {:.2f} dB, rendered depth median abs "
                 "{:.3f} m (coverage {:.2f})\n",
                 step, s.size(), RenderPsnr(s, a, k), RenderPsnr(s, b, k), sd.median_abs_m, sd.coverage);
    }
  }
  return 0;
}
