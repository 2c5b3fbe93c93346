// Summary statistics of an error sequence, with evo's (numpy's) definitions.
#pragma once
#include <vector>

namespace dkvins::eval {

struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;
  int count = 0;
};

// rmse = sqrt(sse / n), sse = sum e^2, std = population standard deviation (numpy np.std,
// ddof = 0), median = middle value or mean of the two middle values (np.median).
// All zero with count 0 for an empty input.
ErrorStats ComputeStats(const std::vector<double>& errors);

}  // namespace dkvins::eval
