#include "perseus/util/bounded_queue.h"

#include <atomic>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace perseus {
namespace {

TEST(BoundedQueue, FifoOrderAndCapacity) {
  BoundedQueue<int> q(2);
  EXPECT_TRUE(q.TryPush(1));
  EXPECT_TRUE(q.TryPush(2));
  EXPECT_FALSE(q.TryPush(3));  // full
  EXPECT_EQ(*q.Pop(), 1);
  EXPECT_EQ(*q.Pop(), 2);
  EXPECT_FALSE(q.TryPop().has_value());
}

TEST(BoundedQueue, ProducerConsumerDeliversEverythingInOrder) {
  BoundedQueue<int> q(3);
  constexpr int kCount = 10000;
  std::thread producer([&] {
    for (int i = 0; i < kCount; ++i) ASSERT_TRUE(q.Push(i));
    q.Shutdown();
  });
  int expected = 0;
  while (auto v = q.Pop()) {
    ASSERT_EQ(*v, expected);
    ++expected;
  }
  producer.join();
  EXPECT_EQ(expected, kCount);
}

TEST(BoundedQueue, ShutdownWakesBlockedProducerAndDrains) {
  BoundedQueue<int> q(1);
  ASSERT_TRUE(q.Push(7));
  std::atomic<bool> push_result{true};
  std::thread blocked([&] { push_result = q.Push(8); });  // blocks: queue is full
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  q.Shutdown();
  blocked.join();
  EXPECT_FALSE(push_result);
  EXPECT_EQ(*q.Pop(), 7);  // queued items still drain
  EXPECT_FALSE(q.Pop().has_value());
  EXPECT_FALSE(q.Push(9));
}

TEST(BoundedQueue, ZeroCapacityIsAPreconditionError) {
  EXPECT_THROW(BoundedQueue<int>(0), PreconditionError);
}

}  // namespace
}  // namespace perseus
