#include "report/loop_summary.h"

#include <fmt/format.h>

namespace selene::report {
namespace {
double Us(int64_t ns) { return static_cast<double>(ns) * 1e-3; }
}  // namespace

nlohmann::json HistogramJsonUs(const LatencyHistogram& h) {
  return {{"p50", Us(h.Quantile(0.5))},   {"p99", Us(h.Quantile(0.99))}, {"p999", Us(h.Quantile(0.999))},
          {"max", Us(h.max())},           {"mean", h.mean() * 1e-3},      {"count", h.count()}};
}

std::string HistogramTextUs(const LatencyHistogram& h) {
  return fmt::format("p50 {:.1f} us  p99 {:.1f} us  p99.9 {:.1f} us  max {:.1f} us  (n={})", Us(h.Quantile(0.5)),
                     Us(h.Quantile(0.99)), Us(h.Quantile(0.999)), Us(h.max()), h.count());
}

}  // namespace selene::report
