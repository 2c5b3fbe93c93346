// Projection of one 3D Gaussian into a view (EWA splatting, Zwicker et al. 2002, as used in
// Kerbl et al. 2023 eq. 5): Sigma' = J W Sigma W^T J^T + dilation * I, where W = R_C_W and J is
// the projection's Jacobian at the mean (view.h), and the backward pass of that projection.
#pragma once
#include "map/gaussian_set.h"
#include "map/raster_options.h"
#include "map/view.h"

namespace dkvins::map {

struct Splat2D {
  bool visible = false;
  Vec2 uv = Vec2::Zero();   // pixel of the mean
  double depth = 0;         // z of the mean in the camera frame (sort key)
  double conic[3] = {0, 0, 0};  // inverse 2D covariance (a, b, c) = [[a, b], [b, c]]
  double opacity = 0;
  double colour[3] = {0, 0, 0};  // seen from this view (spherical_harmonics.h; degree 0: the parameters)
  double radius = 0;        // px: the splat's support is the box uv +- radius
  int tile_x0 = 0, tile_y0 = 0, tile_x1 = -1, tile_y1 = -1;  // inclusive tile range
};

// Gradient of the loss with respect to a splat's 2D quantities (filled by the rasterizer).
struct Splat2DGrad {
  Vec2 uv = Vec2::Zero();
  double conic[3] = {0, 0, 0};
  double opacity = 0;
  double colour[3] = {0, 0, 0};
};

// The set-wide colour layout a projection needs (GaussianSet's channels and sh_degree).
struct ColourModel {
  int channels = 3;
  int sh_degree = 0;
};
inline ColourModel ColourModelOf(const GaussianSet& set) { return {set.channels, set.sh_degree}; }

// With sh_degree > 0 the colour is evaluated once here, along the world-frame direction from the
// camera centre to the mean (3DGS's convention), clamped at 0.
Splat2D ProjectGaussian(const Gaussian& g, const View& view, const RasterOptions& options,
                        const ColourModel& colour = {});

// Chain rule from the 2D gradient to the Gaussian's parameters; adds into *grad. With g_pose,
// also adds this Gaussian's share of dL / d xi for the camera pose perturbed on the left,
// T_C_W <- Exp(xi) T_C_W, xi = (rho, phi) (core/lie.h order): to first order p_C moves by
// rho + phi x p_C and the camera-frame covariance by Hat(phi) C + C Hat(phi)^T, so the pose
// gradient flows through the projected mean and through the 2D covariance (the view-dependent
// Jacobian J and the rotation W), as in the camera-pose gradients of 3DGS SLAM (MonoGS,
// Matsuki et al. 2024, Sec. 3.3). With colour.sh_degree > 0, g_rest (colour.channels x
// ShRestPerChannel values) gets dL / d sh_rest, and the colour's direction adds its terms to the
// mean and to the pose (through the camera centre); clamped channels pass no gradient.
void ProjectGaussianBackward(const Gaussian& g, const View& view, const RasterOptions& options,
                             const Splat2DGrad& d2, GaussianGrad* grad, Vec6* g_pose = nullptr,
                             const ColourModel& colour = {}, double* g_rest = nullptr);

}  // namespace dkvins::map
