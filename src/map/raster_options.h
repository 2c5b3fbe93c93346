// Options of the tile rasterizer (values from Kerbl et al. 2023 where the paper gives them).
#pragma once
#include <array>
#include <string>

namespace dkvins::map {

struct RasterOptions {
  int tile_size = 16;                 // pixels per tile side
  double near_plane = 0.05;           // m: Gaussians closer than this are culled
  double dilation = 0.3;              // px^2 added to the 2D covariance (low-pass, paper Sec. 6)
  double min_alpha = 1.0 / 255.0;     // weaker contributions are skipped
  double max_alpha = 0.99;            // alpha is clamped here (numerical stability)
  double min_transmittance = 1e-4;    // a pixel stops blending below this
  double radius_sigmas = 3.0;         // footprint radius in standard deviations
  int threads = 2;                    // tiles are rendered in parallel; the result does not depend on it
  std::array<double, 3> background = {0.0, 0.0, 0.0};
  std::string Check() const;          // "" when valid
};

}  // namespace dkvins::map
