#include "sweep/sweep_stats.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::sweep {

double Quantile(const std::vector<double>& sorted, double q) {
  SELENE_DEMAND(!sorted.empty() && q >= 0 && q <= 1);
  const double h = static_cast<double>(sorted.size() - 1) * q;
  const auto lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

Summary Summarize(std::vector<double> values) {
  Summary s;
  s.n = static_cast<int64_t>(values.size());
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  // the mean about the smallest value: equal values give exactly their value
  const double shift = values.front();
  double sum = 0;
  for (const double v : values) sum += v - shift;
  s.mean = shift + sum / static_cast<double>(values.size());
  // two passes: the deviations from the mean, not sum of squares minus
  // square of sums (which cancels badly for large, close values)
  double ss = 0;
  for (const double v : values) ss += (v - s.mean) * (v - s.mean);
  s.sd = values.size() > 1 ? std::sqrt(ss / static_cast<double>(values.size() - 1)) : 0.0;
  s.min = values.front();
  s.max = values.back();
  s.p5 = Quantile(values, 0.05);
  s.p50 = Quantile(values, 0.50);
  s.p95 = Quantile(values, 0.95);
  return s;
}

std::optional<double> Correlation(const std::vector<double>& x, const std::vector<double>& y) {
  SELENE_DEMAND(x.size() == y.size());
  if (x.size() < 3) return std::nullopt;
  double mx = 0, my = 0;
  for (size_t k = 0; k < x.size(); ++k) mx += x[k], my += y[k];
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(y.size());
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
    syy += (y[k] - my) * (y[k] - my);
  }
  // a side that does not vary (relative to its size) has no correlation
  const auto flat = [](double ss, double m, size_t n) { return ss <= 1e-24 * (m * m + 1) * static_cast<double>(n); };
  if (flat(sxx, mx, x.size()) || flat(syy, my, y.size())) return std::nullopt;
  return std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
}

}  // namespace selene::sweep
