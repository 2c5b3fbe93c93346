// Rendered depth of a Gaussian set: each Gaussian's colour is replaced by the camera-frame z of
// its mean and the set is blended like an image, then divided by the accumulated opacity, so a
// pixel's depth is the alpha-weighted mean z of the splats it sees (the usual 3DGS depth map).
// Forward only: depth is an evaluation metric here, not a training loss.
#pragma once
#include <vector>

#include "map/gaussian_set.h"
#include "map/raster_options.h"
#include "map/view.h"

namespace dkvins::map {

// Depth in m per pixel (row-major, width * height); 0 where the accumulated opacity is below
// min_coverage (nothing rendered there).
std::vector<double> RenderDepth(const GaussianSet& set, const View& view, const RasterOptions& options,
                                double min_coverage = 0.5);

struct DepthError {
  int pixels = 0;              // pixels where both depths are valid
  double median_abs_m = 0;     // median |rendered - truth|
  double median_rel = 0;       // median |rendered - truth| / truth
  double coverage = 0;         // fraction of truth-valid pixels with a rendered depth
};

// Compares a rendered depth map with a true one (0 or negative: no truth at that pixel).
DepthError CompareDepth(const std::vector<double>& rendered, const std::vector<double>& truth);

}  // namespace dkvins::map
