#include "selene/runtime/handoff.h"

#include <thread>

#include <gtest/gtest.h>

namespace selene {
namespace {

struct Pair {
  int64_t a = 0;
  int64_t b = 0;  // always -a when written
};

TEST(TryLockBox, SetThenGet) {
  TryLockBox<Pair> box;
  uint64_t version = 99;
  Pair p;
  ASSERT_TRUE(box.TryGet(&p, &version));
  EXPECT_EQ(version, 0u);
  box.Set({3, -3});
  ASSERT_TRUE(box.TryGet(&p, &version));
  EXPECT_EQ(p.a, 3);
  EXPECT_EQ(version, 1u);
  EXPECT_TRUE(box.TrySet({4, -4}));
  EXPECT_EQ(box.Get(&version).a, 4);
  EXPECT_EQ(version, 2u);
}

TEST(TryLockBox, ReaderNeverSeesATornValue) {
  TryLockBox<Pair> box;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (int64_t i = 1; i <= 200'000; ++i) box.Set({i, -i});
    done = true;
  });
  int64_t last = 0, got = 0;
  uint64_t last_version = 0;
  // until the writer is done, and at least once (a loaded machine may let
  // the writer finish before the reader's first try)
  while (!done || got == 0) {
    Pair p;
    uint64_t v = 0;
    if (box.TryGet(&p, &v)) {
      // EXPECT and break, not ASSERT: the writer thread must still be joined
      const bool ok = p.b == -p.a && p.a >= last && v >= last_version;  // whole, newest wins
      EXPECT_TRUE(ok) << p.a << " " << p.b << " after " << last;
      if (!ok) break;
      last = p.a;
      last_version = v;
      ++got;
    }
  }
  writer.join();
  EXPECT_EQ(box.Get().a, 200'000);
  EXPECT_GT(got, 0);
}

TEST(SpscQueue, FifoAndFull) {
  SpscQueue<int> q(3);
  EXPECT_EQ(q.capacity(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.TryPush(i));
  EXPECT_FALSE(q.TryPush(99));
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.TryPop(&v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.TryPop(&v));
  EXPECT_THROW(SpscQueue<int>(0), Error);
}

TEST(SpscQueue, TwoThreadsLoseNothingAndKeepOrder) {
  constexpr int64_t kN = 1'000'000;
  SpscQueue<int64_t> q(1024);
  std::thread producer([&] {
    for (int64_t i = 0; i < kN;) {
      if (q.TryPush(i)) ++i;
    }
  });
  int64_t expected = 0;
  bool in_order = true;
  while (expected < kN && in_order) {
    int64_t v;
    if (q.TryPop(&v)) {
      in_order = v == expected;
      EXPECT_EQ(v, expected);
      ++expected;
    }
  }
  if (!in_order) {  // drain so the producer can finish
    for (int64_t v; expected < kN;) expected += q.TryPop(&v);
  }
  producer.join();
  EXPECT_EQ(q.SizeApprox(), 0u);
}

}  // namespace
}  // namespace selene
