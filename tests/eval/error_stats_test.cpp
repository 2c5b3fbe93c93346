#include "eval/error_stats.h"

#include <cmath>

#include <gtest/gtest.h>

namespace dkvins::eval {
namespace {

TEST(ErrorStats, EvenCountMatchesNumpyDefinitions) {
  const ErrorStats s = ComputeStats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);               // np.median: mean of the two middle values
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));      // np.std: population (ddof = 0)
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

TEST(ErrorStats, OddCountAndEmpty) {
  const ErrorStats s = ComputeStats({5.0, 0.5, 2.0});
  EXPECT_DOUBLE_EQ(s.median, 2.0);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  const ErrorStats e = ComputeStats({});
  EXPECT_EQ(e.count, 0);
  EXPECT_EQ(e.rmse, 0.0);
}

}  // namespace
}  // namespace dkvins::eval
