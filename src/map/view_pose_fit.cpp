#include "map/view_pose_fit.h"

#include "core/error.h"
#include "map/rasterizer.h"

namespace dkvins::map {

SE3 FitViewPose(const GaussianSet& set, const View& view, const Image& target, const Exposure& e,
                const TrainOptions& o, int iterations) {
  if (iterations < 0) throw ConfigError("map pose fit: iterations must be >= 0");
  PoseCorrections pose(1, o.pose);
  View v = view;
  for (int it = 0; it < iterations; ++it) {
    v.T_C_W = pose.Corrected(0, view.T_C_W);
    const RenderResult r = Render(set, v, o.raster);
    Image dL_drender;
    double g_log_gain = 0, g_bias = 0;  // the exposure stays fixed
    ExposedLoss(r.image, e, target, o.loss, &dL_drender, &g_log_gain, &g_bias);
    const RenderGradients g = RenderBackward(set, v, o.raster, r, dL_drender, true);
    pose.Step(0, g.pose, double(it) / iterations);
  }
  return pose.Corrected(0, view.T_C_W);
}

}  // namespace dkvins::map
