#include "core/bounded_queue.h"

#include <thread>

#include <gtest/gtest.h>

namespace dkvins {
namespace {

TEST(BoundedQueue, PreservesOrderAcrossThreads) {
  BoundedQueue<int> q(3);
  std::thread producer([&] {
    for (int i = 0; i < 1000; ++i) ASSERT_TRUE(q.Push(i));
    q.Close();
  });
  int expected = 0;
  while (auto v = q.Pop()) {
    EXPECT_EQ(*v, expected++);
    EXPECT_LE(q.Size(), 3u);
  }
  producer.join();
  EXPECT_EQ(expected, 1000);
}

TEST(BoundedQueue, CloseUnblocksAndRejects) {
  BoundedQueue<int> q(1);
  q.Close();
  EXPECT_FALSE(q.Push(1));
  EXPECT_FALSE(q.Pop().has_value());
}

}  // namespace
}  // namespace dkvins
