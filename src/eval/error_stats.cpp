#include "eval/error_stats.h"

#include <algorithm>
#include <cmath>

namespace dkvins::eval {

ErrorStats ComputeStats(const std::vector<double>& errors) {
  ErrorStats s;
  s.count = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  const double n = static_cast<double>(errors.size());
  double sum = 0;
  s.min = errors.front();
  s.max = errors.front();
  for (double e : errors) {
    sum += e;
    s.sse += e * e;
    s.min = std::min(s.min, e);
    s.max = std::max(s.max, e);
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(s.sse / n);
  double var = 0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> v = errors;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
  s.median = v[mid];
  if (v.size() % 2 == 0) {
    const double lower = *std::max_element(v.begin(), v.begin() + static_cast<long>(mid));
    s.median = 0.5 * (lower + s.median);
  }
  return s;
}

}  // namespace dkvins::eval
