// PNG plot of an evaluation: top view (x-y) of the aligned estimate over the ground truth,
// and the translation error over time. Drawn with OpenCV (no plotting library).
#pragma once
#include <string>

#include "eval/metrics.h"

namespace dkvins::eval {

struct PlotOptions {
  int width = 1400;
  int height = 650;
  std::string title;  // shown above the panels, e.g. the estimate file name
};

// Writes the PNG through path.tmp + rename; throws DataError when it cannot be written.
void PlotTrajectories(const std::string& path, const Trajectory& gt_full, const EvalResult& result,
                      const PlotOptions& opt = PlotOptions{});

// "Nice" tick values (1, 2, 5 x 10^k steps) covering [lo, hi] with about `target` ticks.
std::vector<double> NiceTicks(double lo, double hi, int target);

}  // namespace dkvins::eval
