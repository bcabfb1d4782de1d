#include "selene/runtime/log.h"

#include <time.h>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "selene/runtime/check.h"

namespace selene::log {
namespace {

spdlog::logger& Logger() {
  // Messages go to stderr so that stdout stays machine-readable
  // (bench figures, --json output).
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::stderr_color_mt("selene");
    l->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    l->set_level(spdlog::level::info);
    return l;
  }();
  return *logger;
}

spdlog::level::level_enum ToSpd(Level level) {
  switch (level) {
    case Level::kTrace: return spdlog::level::trace;
    case Level::kDebug: return spdlog::level::debug;
    case Level::kInfo: return spdlog::level::info;
    case Level::kWarn: return spdlog::level::warn;
    case Level::kError: return spdlog::level::err;
    case Level::kOff: return spdlog::level::off;
  }
  return spdlog::level::info;
}

std::atomic<Level> g_level{Level::kInfo};

}  // namespace

Level ParseLevel(std::string_view text) {
  if (text == "trace") return Level::kTrace;
  if (text == "debug") return Level::kDebug;
  if (text == "info") return Level::kInfo;
  if (text == "warn") return Level::kWarn;
  if (text == "error") return Level::kError;
  if (text == "off") return Level::kOff;
  SELENE_THROW_UNLESS(false, "unknown log level '{}': expected one of trace, debug, info, warn, error, off",
                      text);
  return Level::kInfo;
}

void SetLevel(Level level) {
  g_level.store(level, std::memory_order_relaxed);
  Logger().set_level(ToSpd(level));
}

Level GetLevel() { return g_level.load(std::memory_order_relaxed); }

bool Enabled(Level level) {
  return level != Level::kOff && level >= g_level.load(std::memory_order_relaxed);
}

void Write(Level level, std::string_view message) { Logger().log(ToSpd(level), message); }

bool Throttle::Allow(int64_t now_ns, uint64_t* suppressed) {
  int64_t last = last_ns_.load(std::memory_order_relaxed);
  if (last != INT64_MIN && now_ns - last < period_ns_) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  if (!last_ns_.compare_exchange_strong(last, now_ns, std::memory_order_relaxed)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  *suppressed = dropped_.exchange(0, std::memory_order_relaxed);
  return true;
}

int64_t MonotonicNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace selene::log
