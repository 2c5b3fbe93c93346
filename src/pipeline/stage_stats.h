// Summaries of per-frame stage times for stats.json (median, p99: core/sample_stats.h).
#pragma once
#include <vector>

#include <nlohmann/json.hpp>

namespace dkvins::pipeline {

struct TimingSummary {
  double mean = 0, median = 0, p99 = 0, max = 0;
  int count = 0;
};
TimingSummary Summarize(std::vector<double> ms);
nlohmann::json ToJson(const TimingSummary& s);

}  // namespace dkvins::pipeline
