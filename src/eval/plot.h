// PNG plot of an evaluation of one or several estimates against one ground truth: top view (x-y)
// and side view (x-z) of the aligned estimates with the ground truth drawn on top of them (thin,
// dark) and start (circle) / end (square) markers, translation and rotation error over time.
// Drawn with OpenCV (no plotting library).
#pragma once
#include <string>

#include "eval/metrics.h"

namespace dkvins::eval {

struct PlotOptions {
  int width = 1400;
  int height = 1100;
  std::string title;  // shown above the panels, e.g. the estimate file name
};

struct NamedResult {
  std::string name;  // legend label, e.g. the estimate's file name
  const EvalResult* result = nullptr;
};

// Writes the PNG through path.tmp + rename; throws DataError when it cannot be written.
void PlotTrajectories(const std::string& path, const Trajectory& gt_full, const EvalResult& result,
                      const PlotOptions& opt = PlotOptions{});
void PlotEvaluations(const std::string& path, const Trajectory& gt_full, const std::vector<NamedResult>& results,
                     const PlotOptions& opt = PlotOptions{});

// "Nice" tick values (1, 2, 5 x 10^k steps) covering [lo, hi] with about `target` ticks.
std::vector<double> NiceTicks(double lo, double hi, int target);

}  // namespace dkvins::eval
