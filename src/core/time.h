// Time inside dkvins is int64 nanoseconds; seconds appear only at file edges (TUM).
#pragma once
#include <cmath>
#include <cstdint>

namespace dkvins {

using Timestamp = std::int64_t;  // nanoseconds

constexpr double kNsToSec = 1e-9;
inline double ToSeconds(Timestamp t) { return static_cast<double>(t) * kNsToSec; }
inline Timestamp FromSeconds(double s) { return static_cast<Timestamp>(std::llround(s * 1e9)); }

}  // namespace dkvins
