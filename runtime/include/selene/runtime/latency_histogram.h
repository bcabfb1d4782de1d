// A fixed-memory histogram of non-negative durations in nanoseconds, for
// loop statistics (jitter, step time). Log-linear buckets: exact below 128 ns,
// then 64 buckets per power of two, so any percentile is within 1/64 (1.6 %)
// of the true value. Recording is O(1), never allocates and never fails.
#pragma once

#include <array>
#include <cstdint>

namespace selene {

class LatencyHistogram {
 public:
  static constexpr int kSubBits = 6;
  static constexpr int kSub = 1 << kSubBits;          // buckets per octave
  static constexpr int kLinear = 2 * kSub;             // exact buckets [0, 128)
  static constexpr int kBuckets = kLinear + 56 * kSub; // up to 2^62 ns

  // Negative values are recorded as 0. The sum behind mean() saturates at
  // INT64_MAX.
  void Record(int64_t value_ns);
  void Reset() { *this = LatencyHistogram{}; }

  int64_t count() const { return count_; }
  int64_t min() const { return count_ ? min_ : 0; }
  int64_t max() const { return max_; }
  double mean() const { return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0; }
  // The value at quantile q in [0, 1]: the upper edge of the bucket holding
  // the ceil(q * count)-th smallest sample, clamped to the exact max.
  // Returns 0 when empty.
  int64_t Quantile(double q) const;

  // Bucket geometry, exposed for tests.
  static int BucketOf(int64_t value_ns);
  static int64_t BucketLow(int bucket);
  static int64_t BucketHigh(int bucket);  // inclusive

 private:
  std::array<uint64_t, kBuckets> buckets_{};
  int64_t count_ = 0;
  int64_t sum_ = 0;
  int64_t min_ = INT64_MAX;
  int64_t max_ = 0;
};

}  // namespace selene
