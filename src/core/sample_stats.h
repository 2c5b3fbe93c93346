// Order statistics of samples (timings, errors) and the process's peak memory: the one definition
// that stats.json, the CLI summaries and the benchmarks share.
//   Median: the middle value, or the mean of the two middle values for an even count.
//   Percentile(p), p in (0, 1]: nearest rank, the ceil(p * n)-th smallest value (p = 0.99 of 100
//   samples is the 99th, of 10 samples the largest).
// Both return NaN for no samples.
#pragma once
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace dkvins {

inline double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size()));
  return v[static_cast<size_t>(std::max(rank, 1.0)) - 1];
}

// Peak resident memory of this process so far, MiB (getrusage: Linux reports KiB).
inline double PeakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

}  // namespace dkvins
