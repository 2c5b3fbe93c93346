// Cutting the IMU samples of one keyframe interval [t0, t1] out of a sorted sample stream.
#pragma once
#include "core/diagnostics.h"
#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::imu {

// Linear interpolation of gyro and accel between a and b at time t (a.t <= t <= b.t).
ImuSample InterpolateSample(const ImuSample& a, const ImuSample& b, Timestamp t);

// True if the finite samples of `sorted` reach from t0 or earlier to t1 or later.
bool CoversInterval(const ImuSamples& sorted, Timestamp t0, Timestamp t1);

// The samples for preintegration over [t0, t1]: the first at exactly t0 and the last at exactly
// t1 (linearly interpolated between the neighbouring samples), the samples strictly inside in
// between. `sorted` must be sorted by time. Non-finite samples are dropped (with a warning).
// Where the stream does not cover an end, the nearest sample is held (zero-order) and a warning
// is recorded. Throws dkvins::Error if t1 < t0; returns {} (with a warning) if no usable sample.
ImuSamples SamplesInInterval(const ImuSamples& sorted, Timestamp t0, Timestamp t1,
                             Diagnostics* diag = nullptr);

// True if all components of the sample are finite numbers.
bool IsFinite(const ImuSample& s);

}  // namespace dkvins::imu
