#include "selene/runtime/latency_histogram.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace selene {

int LatencyHistogram::BucketOf(int64_t v) {
  if (v < kLinear) return static_cast<int>(v);
  const int msb = 63 - std::countl_zero(static_cast<uint64_t>(v));
  const int shift = msb - kSubBits;              // >= 1
  const int top = static_cast<int>(v >> shift);  // in [kSub, 2 kSub)
  return std::min(kLinear + (shift - 1) * kSub + (top - kSub), kBuckets - 1);
}

int64_t LatencyHistogram::BucketLow(int b) {
  if (b < kLinear) return b;
  const int shift = (b - kLinear) / kSub + 1;
  const int64_t top = kSub + (b - kLinear) % kSub;
  return top << shift;
}

int64_t LatencyHistogram::BucketHigh(int b) {
  if (b < kLinear) return b;
  const int shift = (b - kLinear) / kSub + 1;
  // low + (width - 1): the top bucket ends at INT64_MAX, and low + width
  // would overflow there (found by UBSan under the asan preset)
  return BucketLow(b) + ((int64_t{1} << shift) - 1);
}

void LatencyHistogram::Record(int64_t v) {
  v = std::max<int64_t>(v, 0);
  ++buckets_[BucketOf(v)];
  ++count_;
  // saturated: a few samples near INT64_MAX (a validator's stale frame from
  // a log whose clock jumps) must not overflow the sum
  if (__builtin_add_overflow(sum_, v, &sum_)) sum_ = INT64_MAX;
  min_ = std::min(min_, v);
  max_ = std::max(max_, v);
}

int64_t LatencyHistogram::Quantile(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  const auto rank = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(q * static_cast<double>(count_))));
  int64_t seen = 0;
  for (int b = 0; b < kBuckets; ++b) {
    seen += static_cast<int64_t>(buckets_[b]);
    if (seen >= rank) return std::min(BucketHigh(b), max_);
  }
  return max_;
}

}  // namespace selene
