#include "eval/association.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::eval {
namespace {

Trajectory Stamps(const std::vector<Timestamp>& ts) {
  Trajectory t;
  for (Timestamp s : ts) t.push_back({s, SE3()});
  return t;
}

constexpr Timestamp kMs = 1000000;

TEST(Associate, NearestStampWithinMaxDiff) {
  const Trajectory gt = Stamps({0, 5 * kMs, 10 * kMs, 15 * kMs, 20 * kMs, 25 * kMs, 30 * kMs});
  // 2 ms -> 0; 8 ms -> 10 ms; 50 ms: 20 ms away from 30 ms -> dropped.
  const Trajectory est = Stamps({2 * kMs, 8 * kMs, 50 * kMs});
  const Association a = Associate(est, gt, 0.01);
  ASSERT_EQ(a.size(), 2);
  EXPECT_EQ(a.est_index, (std::vector<int>{0, 1}));
  EXPECT_EQ(a.gt_index, (std::vector<int>{0, 2}));
}

TEST(Associate, MaxDiffIsInclusiveAndTiesTakeTheFirst) {
  const Trajectory gt = Stamps({0, 20 * kMs, 100 * kMs});
  const Trajectory est = Stamps({10 * kMs, 110 * kMs, 111 * kMs});
  const Association a = Associate(est, gt, 0.01);
  // 10 ms is exactly between 0 and 20 ms: the first (index 0); 110 ms is exactly 10 ms away.
  ASSERT_EQ(a.size(), 2);
  EXPECT_EQ(a.gt_index, (std::vector<int>{0, 2}));
  EXPECT_EQ(a.est_index, (std::vector<int>{0, 1}));
}

TEST(Associate, DuplicatedEstimateStampsAreAllKept) {
  const Trajectory gt = Stamps({0, 5 * kMs, 10 * kMs, 15 * kMs, 20 * kMs, 25 * kMs});
  const Trajectory est = Stamps({4 * kMs, 4 * kMs, 21 * kMs});
  const Association a = Associate(est, gt, 0.01);
  EXPECT_EQ(a.est_index, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(a.gt_index, (std::vector<int>{1, 1, 4}));
}

TEST(Associate, DuplicatedGroundTruthStampsPickTheFirst) {
  const Trajectory gt = Stamps({0, 10 * kMs, 10 * kMs, 10 * kMs, 30 * kMs});
  const Trajectory est = Stamps({12 * kMs, 8 * kMs});
  const Association a = Associate(est, gt, 0.01);
  EXPECT_EQ(a.gt_index, (std::vector<int>{1, 1}));
}

TEST(Associate, IteratesTheShorterTrajectoryLikeEvo) {
  // Estimate denser than the ground truth: each gt pose gets its nearest estimate.
  const Trajectory gt = Stamps({10 * kMs, 40 * kMs});
  const Trajectory est = Stamps({0, 9 * kMs, 12 * kMs, 30 * kMs, 38 * kMs, 41 * kMs, 60 * kMs});
  const Association a = Associate(est, gt, 0.01);
  EXPECT_EQ(a.gt_index, (std::vector<int>{0, 1}));
  EXPECT_EQ(a.est_index, (std::vector<int>{1, 5}));
}

TEST(Associate, UnsortedInputStillFindsTheNearest) {
  const Trajectory gt = Stamps({30 * kMs, 0, 20 * kMs, 10 * kMs, 40 * kMs, 50 * kMs});
  const Trajectory est = Stamps({19 * kMs, 1 * kMs});
  const Association a = Associate(est, gt, 0.01);
  EXPECT_EQ(a.gt_index, (std::vector<int>{2, 1}));
}

TEST(Associate, NothingWithinMaxDiffIsDataError) {
  EXPECT_THROW(Associate(Stamps({0, kMs}), Stamps({100 * kMs, 200 * kMs, 300 * kMs}), 0.01), DataError);
  EXPECT_THROW(Associate(Trajectory{}, Stamps({0}), 0.01), DataError);
}

}  // namespace
}  // namespace dkvins::eval
