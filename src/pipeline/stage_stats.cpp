#include "pipeline/stage_stats.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dkvins::pipeline {

TimingSummary Summarize(std::vector<double> ms) {
  TimingSummary s;
  s.count = static_cast<int>(ms.size());
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  s.mean = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
  const size_t n = ms.size();
  s.median = n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
  s.p99 = ms[std::min(n - 1, static_cast<size_t>(std::ceil(0.99 * n)) - 1)];
  s.max = ms.back();
  return s;
}

nlohmann::json ToJson(const TimingSummary& s) {
  return {{"mean_ms", s.mean}, {"median_ms", s.median}, {"p99_ms", s.p99}, {"max_ms", s.max}, {"count", s.count}};
}

double PeakMemoryMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // Linux reports KiB
}

}  // namespace dkvins::pipeline
