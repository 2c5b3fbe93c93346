#include "pipeline/stage_stats.h"

#include <algorithm>
#include <numeric>

#include "core/sample_stats.h"

namespace dkvins::pipeline {

TimingSummary Summarize(std::vector<double> ms) {
  TimingSummary s;
  s.count = static_cast<int>(ms.size());
  if (ms.empty()) return s;
  s.mean = std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  s.median = Median(ms);
  s.p99 = Percentile(ms, 0.99);
  s.max = *std::max_element(ms.begin(), ms.end());
  return s;
}

nlohmann::json ToJson(const TimingSummary& s) {
  return {{"mean_ms", s.mean}, {"median_ms", s.median}, {"p99_ms", s.p99}, {"max_ms", s.max}, {"count", s.count}};
}

}  // namespace dkvins::pipeline
