#include "map/depth_render.h"

#include <cmath>

#include "core/error.h"
#include "core/sample_stats.h"
#include "map/rasterizer.h"

namespace dkvins::map {

std::vector<double> RenderDepth(const GaussianSet& set, const View& view, const RasterOptions& options,
                                double min_coverage) {
  GaussianSet z_set;
  z_set.channels = 1;
  z_set.gaussians = set.gaussians;
  for (Gaussian& g : z_set.gaussians) g.p[kColour] = (view.T_C_W * g.mean()).z();
  RasterOptions o = options;
  o.background = {0.0, 0.0, 0.0};
  const RenderResult r = Render(z_set, view, o);
  std::vector<double> depth(r.image.pixels(), 0.0);
  for (size_t i = 0; i < depth.size(); ++i) {
    const double coverage = 1.0 - r.transmittance[i];
    if (coverage >= min_coverage) depth[i] = r.image.data[i] / coverage;
  }
  return depth;
}

DepthError CompareDepth(const std::vector<double>& rendered, const std::vector<double>& truth) {
  if (rendered.size() != truth.size()) throw Error("map depth error: rendered and true depth differ in size");
  std::vector<double> abs_err, rel_err;
  int truth_valid = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!(truth[i] > 0)) continue;
    ++truth_valid;
    if (!(rendered[i] > 0)) continue;
    abs_err.push_back(std::abs(rendered[i] - truth[i]));
    rel_err.push_back(abs_err.back() / truth[i]);
  }
  DepthError e;
  e.pixels = static_cast<int>(abs_err.size());
  e.coverage = truth_valid > 0 ? double(abs_err.size()) / truth_valid : 0.0;
  if (!abs_err.empty()) {
    e.median_abs_m = Median(abs_err);
    e.median_rel = Median(rel_err);
  }
  return e;
}

}  // namespace dkvins::map
