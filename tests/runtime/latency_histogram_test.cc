#include "selene/runtime/latency_histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace selene {
namespace {

TEST(LatencyHistogram, BucketsTileTheRangeWithoutGaps) {
  for (int b = 0; b + 1 < LatencyHistogram::kBuckets; ++b) {
    ASSERT_EQ(LatencyHistogram::BucketHigh(b) + 1, LatencyHistogram::BucketLow(b + 1)) << b;
    ASSERT_EQ(LatencyHistogram::BucketOf(LatencyHistogram::BucketLow(b)), b);
    ASSERT_EQ(LatencyHistogram::BucketOf(LatencyHistogram::BucketHigh(b)), b);
    // relative width bounds the quantile error
    const double lo = static_cast<double>(LatencyHistogram::BucketLow(b));
    const double width = static_cast<double>(LatencyHistogram::BucketHigh(b) - LatencyHistogram::BucketLow(b) + 1);
    if (b >= LatencyHistogram::kLinear) {
      ASSERT_LE(width / lo, 1.0 / 64 + 1e-12) << b;
    }
  }
}

TEST(LatencyHistogram, SmallValuesAreExact) {
  LatencyHistogram h;
  for (int v = 0; v < 100; ++v) h.Record(v);
  EXPECT_EQ(h.count(), 100);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.max(), 99);
  EXPECT_EQ(h.Quantile(0.5), 49);
  EXPECT_EQ(h.Quantile(1.0), 99);
  EXPECT_DOUBLE_EQ(h.mean(), 49.5);
}

TEST(LatencyHistogram, QuantilesMatchSortedSampleWithinBucketWidth) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> dist(std::log(20'000.0), 1.0);  // ~20 us, heavy tail
  LatencyHistogram h;
  std::vector<int64_t> sample;
  for (int i = 0; i < 200'000; ++i) {
    const auto v = static_cast<int64_t>(dist(rng));
    sample.push_back(v);
    h.Record(v);
  }
  std::sort(sample.begin(), sample.end());
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const auto exact = sample[static_cast<size_t>(std::ceil(q * sample.size())) - 1];
    const auto est = h.Quantile(q);
    EXPECT_GE(est, exact) << q;  // upper edge of the bucket
    EXPECT_LE(static_cast<double>(est - exact), static_cast<double>(exact) / 64 + 1) << q;
  }
  EXPECT_EQ(h.max(), sample.back());
}

// Found by the can_fuzz target (UBSan): the command validator records a
// saturated latency for a frame stamped far from now, and two of them
// overflowed the sum (signed overflow).
TEST(LatencyHistogram, HugeValuesSaturateTheSum) {
  LatencyHistogram h;
  h.Record(INT64_MAX);
  h.Record(INT64_MAX);
  h.Record(5);
  EXPECT_EQ(h.count(), 3);
  EXPECT_EQ(h.max(), INT64_MAX);
  EXPECT_EQ(h.min(), 5);
  EXPECT_DOUBLE_EQ(h.mean(), static_cast<double>(INT64_MAX) / 3);
  EXPECT_EQ(h.Quantile(1.0), INT64_MAX);
}

TEST(LatencyHistogram, EmptyAndNegative) {
  LatencyHistogram h;
  EXPECT_EQ(h.Quantile(0.99), 0);
  EXPECT_EQ(h.min(), 0);
  h.Record(-5);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.count(), 1);
  h.Record(int64_t{1} << 61);
  EXPECT_EQ(h.max(), int64_t{1} << 61);
  h.Reset();
  EXPECT_EQ(h.count(), 0);
}

}  // namespace
}  // namespace selene
