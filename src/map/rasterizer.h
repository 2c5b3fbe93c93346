// Tile-based CPU rasterizer of a Gaussian set (Kerbl et al. 2023, Sec. 6): every visible
// Gaussian is projected (splat_projection.h), listed in each 16x16 tile its 3-sigma footprint
// touches, each tile's list is sorted front to back by depth (ties by index), and each pixel
// blends front to back, C = sum_i c_i a_i T_i, T_i = prod_{j<i} (1 - a_j),
// a_i = o_i exp(-0.5 d^T Sigma'^-1 d) inside the splat's support box (uv +- 3 sigma), stopping
// once T would fall below min_transmittance.
// Tiles run on several threads; each pixel is owned by one tile, and the backward pass writes
// per-(tile, Gaussian) gradients that are summed in list order, so results do not depend on
// the thread count.
#pragma once
#include <vector>

#include "map/gaussian_set.h"
#include "map/image.h"
#include "map/raster_options.h"
#include "map/splat_projection.h"
#include "map/view.h"

namespace dkvins::map {

struct RenderResult {
  Image image;                          // blended colour (+ background * final transmittance)
  std::vector<double> transmittance;    // final T per pixel (1 - accumulated opacity)
  std::vector<Splat2D> splats;          // per Gaussian
  std::vector<int> tile_start;          // tile t's entries: list[tile_start[t] .. tile_start[t+1])
  std::vector<int> list;                // Gaussian indices, per tile front to back
  std::vector<int> last_entry;          // per pixel: one past the last list entry that contributed
};

RenderResult Render(const GaussianSet& set, const View& view, const RasterOptions& options);

// Accumulated opacity 1 - T of a render, as an image (for seeding: where the map is empty).
Image Coverage(const RenderResult& r);

struct RenderGradients {
  std::vector<GaussianGrad> params;   // dL/d parameters, per Gaussian
  std::vector<double> sh_rest;        // dL/d sh_rest, set.RestStride() values per Gaussian (SH degree > 0)
  std::vector<double> uv_norm;        // |dL/d uv| per Gaussian in NDC units (densification)
  std::vector<bool> visible;
  // With want_pose: dL / d xi for T_C_W <- Exp(xi) T_C_W, xi = (rho, phi) (splat_projection.h).
  Vec6 pose = Vec6::Zero();
};

// Backward pass for dL/d image (same shape as r.image); want_pose adds the camera pose gradient
// (summed over the Gaussians in index order, so it does not depend on the thread count).
RenderGradients RenderBackward(const GaussianSet& set, const View& view, const RasterOptions& options,
                               const RenderResult& r, const Image& dL_dimage, bool want_pose = false);

}  // namespace dkvins::map
