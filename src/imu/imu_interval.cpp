#include "imu/imu_interval.h"

#include <algorithm>
#include <string>

#include "core/error.h"

namespace dkvins::imu {
namespace {

constexpr const char* kSource = "imu interval";

void Warn(Diagnostics* diag, const std::string& msg) {
  if (diag) diag->Warn(kSource, 0, msg);
}

}  // namespace

bool IsFinite(const ImuSample& s) { return s.gyro.allFinite() && s.accel.allFinite(); }

ImuSample InterpolateSample(const ImuSample& a, const ImuSample& b, Timestamp t) {
  ImuSample s;
  s.t = t;
  if (b.t <= a.t) {
    s.gyro = a.gyro;
    s.accel = a.accel;
    return s;
  }
  const double u = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  s.gyro = (1.0 - u) * a.gyro + u * b.gyro;
  s.accel = (1.0 - u) * a.accel + u * b.accel;
  return s;
}

bool CoversInterval(const ImuSamples& sorted, Timestamp t0, Timestamp t1) {
  Timestamp first = 0, last = 0;
  bool any = false;
  for (const ImuSample& s : sorted) {
    if (!IsFinite(s)) continue;
    if (!any) first = s.t;
    last = s.t;
    any = true;
  }
  return any && first <= t0 && last >= t1;
}

ImuSamples SamplesInInterval(const ImuSamples& sorted, Timestamp t0, Timestamp t1, Diagnostics* diag) {
  if (t1 < t0)
    throw Error("SamplesInInterval: interval end " + std::to_string(t1) + " ns is before its start " +
                std::to_string(t0) + " ns");
  // Finite samples only, keeping order.
  ImuSamples good;
  good.reserve(sorted.size());
  int dropped = 0;
  for (const ImuSample& s : sorted) {
    if (IsFinite(s))
      good.push_back(s);
    else
      ++dropped;
  }
  if (dropped > 0) Warn(diag, "dropped " + std::to_string(dropped) + " non-finite IMU sample(s)");
  if (good.empty()) {
    Warn(diag, "no usable IMU sample for interval [" + std::to_string(t0) + ", " + std::to_string(t1) + "] ns");
    return {};
  }
  auto by_time = [](const ImuSample& s, Timestamp t) { return s.t < t; };

  auto value_at = [&](Timestamp t) -> ImuSample {
    auto it = std::lower_bound(good.begin(), good.end(), t, by_time);  // first with s.t >= t
    if (it == good.end()) {
      Warn(diag, "IMU data ends at " + std::to_string(good.back().t) + " ns, before " + std::to_string(t) +
                     " ns: holding the last sample");
      ImuSample s = good.back();
      s.t = t;
      return s;
    }
    if (it->t == t) return *it;
    if (it == good.begin()) {
      Warn(diag, "IMU data starts at " + std::to_string(good.front().t) + " ns, after " + std::to_string(t) +
                     " ns: holding the first sample");
      ImuSample s = good.front();
      s.t = t;
      return s;
    }
    return InterpolateSample(*(it - 1), *it, t);
  };

  ImuSamples out;
  out.push_back(value_at(t0));
  if (t1 == t0) return out;
  auto it = std::upper_bound(good.begin(), good.end(), t0,
                             [](Timestamp t, const ImuSample& s) { return t < s.t; });  // first s.t > t0
  for (; it != good.end() && it->t < t1; ++it) {
    if (it->t == out.back().t) continue;  // duplicate timestamp
    out.push_back(*it);
  }
  out.push_back(value_at(t1));
  return out;
}

}  // namespace dkvins::imu
