// Loop statistics as text and JSON, shared by `selene run` and `selene bench`.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "selene/runtime/latency_histogram.h"

namespace selene::report {

// {"p50": .., "p99": .., "p999": .., "max": .., "mean": .., "count": ..} in us.
nlohmann::json HistogramJsonUs(const LatencyHistogram& h);
// "p50 1.2 us  p99 3.4 us  p99.9 5.6 us  max 7.8 us"
std::string HistogramTextUs(const LatencyHistogram& h);

}  // namespace selene::report
