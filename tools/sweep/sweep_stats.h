// Statistics of a sweep: the figures of its runs' reports, summarised
// (mean, sd, percentiles), and how each figure goes with each parameter.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace selene::sweep {

// The q-quantile (0 <= q <= 1) of sorted values, interpolated linearly
// between closest ranks: h = (n - 1) q, x[floor h] + (h - floor h)(x[floor h + 1] -
// x[floor h]) (Hyndman and Fan's type 7, as R and NumPy by default).
// Precondition: sorted non-empty.
double Quantile(const std::vector<double>& sorted, double q);

struct Summary {
  int64_t n = 0;
  double mean = 0, sd = 0;  // sd: the sample standard deviation (n - 1); 0 for n = 1
  double min = 0, max = 0, p5 = 0, p50 = 0, p95 = 0;
};

// Of any values (unsorted); n = 0 gives all zeros.
Summary Summarize(std::vector<double> values);

// Pearson's correlation of paired values; nullopt with fewer than 3 pairs or
// a constant side.
std::optional<double> Correlation(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace selene::sweep
