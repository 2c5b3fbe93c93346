// Test-time pose optimisation of a view the map was not trained on (the map frozen), as NeRF /
// 3DGS evaluations with estimated poses align each test camera to the trained model before
// scoring it (e.g. BARF, Lin et al. 2021, Sec. 4; NeRF--, Wang et al. 2021): only the view's six
// pose parameters are fitted to its image, so the score measures the map and not the pose error.
#pragma once
#include "map/gaussian_set.h"
#include "map/trainer.h"

namespace dkvins::map {

// `iterations` Adam steps of a left correction of view.T_C_W (PoseCorrections with
// options.pose's learning rates, decay and prior) against target, with the exposure e fixed;
// returns the fitted T_C_W (view.T_C_W when iterations is 0).
SE3 FitViewPose(const GaussianSet& set, const View& view, const Image& target, const Exposure& e,
                const TrainOptions& options, int iterations);

}  // namespace dkvins::map
