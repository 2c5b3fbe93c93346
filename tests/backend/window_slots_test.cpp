// WindowSlots: retiring a frame moves the later frames down one index without moving them in
// memory (the marginalization prior and the solver hold pointers into them).
#include "backend/window_slots.h"

#include <vector>

#include <gtest/gtest.h>

namespace dkvins::backend {
namespace {

struct Block {
  double x[3] = {0, 0, 0};
};

TEST(WindowSlots, RetireKeepsTheAddressesOfTheFramesThatMoveDown) {
  WindowSlots<Block> w(5);
  ASSERT_EQ(w.capacity(), 5);
  std::vector<const double*> at;
  for (int i = 0; i < 5; ++i) {
    w[i].x[0] = i;
    at.push_back(w[i].x);
  }
  w.Retire(0);  // marginalize the oldest
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(w[i].x[0], i + 1);
    EXPECT_EQ(w[i].x, at[i + 1]);
  }
  EXPECT_EQ(w[4].x, at[0]);  // the retired slot, free for the next frame
  w.Retire(2);               // drop the frame at index 2 (value 3): 1 2 4 0 3
  const double expect[] = {1, 2, 4, 0, 3};
  const int slot[] = {1, 2, 4, 0, 3};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(w[i].x[0], expect[i]);
    EXPECT_EQ(w[i].x, at[slot[i]]);
  }
  w.Retire(4);  // the last slot: nothing moves
  EXPECT_EQ(w[4].x, at[3]);
}

}  // namespace
}  // namespace dkvins::backend
