#include "imu/imu_interval.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::imu {
namespace {

ImuSamples Ramp() {
  // gyro = (t, 2t, -t) in seconds, accel = (1, t, 0): linear, so interpolation is exact.
  ImuSamples s;
  for (int k = 0; k <= 10; ++k) {
    ImuSample x;
    x.t = k * 10'000'000;  // 100 Hz
    const double t = ToSeconds(x.t);
    x.gyro = Vec3(t, 2 * t, -t);
    x.accel = Vec3(1, t, 0);
    s.push_back(x);
  }
  return s;
}

TEST(ImuInterval, InterpolatesEndsExactly) {
  const ImuSamples s = Ramp();
  Diagnostics d;
  const ImuSamples out = SamplesInInterval(s, 15'000'000, 42'000'000, &d);
  ASSERT_EQ(out.size(), 5u);  // 15, 20, 30, 40, 42 ms
  EXPECT_EQ(out.front().t, 15'000'000);
  EXPECT_EQ(out.back().t, 42'000'000);
  EXPECT_EQ(out[1].t, 20'000'000);
  EXPECT_LT((out.front().gyro - Vec3(0.015, 0.030, -0.015)).norm(), 1e-15);
  EXPECT_LT((out.back().accel - Vec3(1, 0.042, 0)).norm(), 1e-15);
  EXPECT_EQ(d.NumWarnings(), 0);
}

TEST(ImuInterval, EndsOnSamplesAreNotDuplicated) {
  const ImuSamples out = SamplesInInterval(Ramp(), 20'000'000, 40'000'000);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].t, 20'000'000);
  EXPECT_EQ(out[1].t, 30'000'000);
  EXPECT_EQ(out[2].t, 40'000'000);
}

TEST(ImuInterval, ZeroLengthGivesOneSample) {
  const ImuSamples out = SamplesInInterval(Ramp(), 25'000'000, 25'000'000);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].accel.y(), 0.025, 1e-15);
}

TEST(ImuInterval, CoverageAndHoldWithWarning) {
  const ImuSamples s = Ramp();
  EXPECT_TRUE(CoversInterval(s, 0, 100'000'000));
  EXPECT_FALSE(CoversInterval(s, -1, 50'000'000));
  EXPECT_FALSE(CoversInterval(s, 0, 100'000'001));
  Diagnostics d;
  const ImuSamples out = SamplesInInterval(s, 90'000'000, 120'000'000, &d);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out.back().t, 120'000'000);
  EXPECT_EQ(out.back().gyro, s.back().gyro);
  EXPECT_TRUE(d.Contains("holding the last sample"));
  Diagnostics d2;
  SamplesInInterval(s, -5, 10'000'000, &d2);
  EXPECT_TRUE(d2.Contains("holding the first sample"));
}

TEST(ImuInterval, DropsNonFiniteAndRejectsReversedInterval) {
  ImuSamples s = Ramp();
  s[2].accel.x() = std::nan("");
  Diagnostics d;
  const ImuSamples out = SamplesInInterval(s, 15'000'000, 35'000'000, &d);
  ASSERT_EQ(out.size(), 3u);  // 15 (between 10 and 30 now), 30, 35
  for (const ImuSample& x : out) EXPECT_TRUE(IsFinite(x));
  EXPECT_LT((out[0].gyro - Vec3(0.015, 0.030, -0.015)).norm(), 1e-15);
  EXPECT_TRUE(d.Contains("non-finite"));
  EXPECT_THROW(SamplesInInterval(s, 10, 5), Error);
  Diagnostics d3;
  EXPECT_TRUE(SamplesInInterval({}, 0, 10, &d3).empty());
  EXPECT_TRUE(d3.Contains("no usable IMU sample"));
}

}  // namespace
}  // namespace dkvins::imu
