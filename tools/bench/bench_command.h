// `selene bench loop`: runs the fixed-rate loop on the wall clock with a
// step of a given busy time and prints wake-up jitter, step time and misses.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "selene/runtime/realtime.h"

namespace selene::bench {

struct BenchLoopOptions {
  double rate_hz = 1000.0;
  double duration_s = 10.0;
  double spin_us = 150.0;
  double nap_us = 0.0;   // longest single sleep (0: one sleep per cycle)
  double work_us = 0.0;  // busy time inside each step
  RealtimeSettings realtime;
};

// Runs the benchmark and returns its figures (jitter and step time in us).
nlohmann::json BenchLoop(const BenchLoopOptions& options);

// The median of a benchmark's samples (the upper one of an even count; 0
// for none), as every `selene bench` reports it.
inline double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// A few lines a person reads at a glance, from a bench command's JSON
// (`which`: rover, soil, predict, render, can, dds): the figures that matter,
// with their units. The JSON stays on stdout for scripts; this goes to
// stderr.
std::string BenchSummary(const std::string& which, const nlohmann::json& j);

}  // namespace selene::bench
