// Logging. A thin layer over spdlog (kept private to this library) so that
// the rest of the code sees only fmt-style calls and levels.
//
// SELENE_LOG_THROTTLED(level, period_s, fmt, ...) logs at most once per
// period from one call site and counts what it suppressed; the next message
// from that site says how many were dropped. Safe to use from the loop for
// rare events (an overrun), never for per-tick output.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace selene::log {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError, kOff };

// Parses "trace", "debug", "info", "warn", "error", "off". Throws
// selene::Error naming the text otherwise.
Level ParseLevel(std::string_view text);
void SetLevel(Level level);
Level GetLevel();
bool Enabled(Level level);

void Write(Level level, std::string_view message);

template <typename... Args>
void Log(Level level, fmt::format_string<Args...> format, Args&&... args) {
  if (!Enabled(level)) return;
  Write(level, fmt::format(format, std::forward<Args>(args)...));
}
template <typename... Args>
void Trace(fmt::format_string<Args...> f, Args&&... a) { Log(Level::kTrace, f, std::forward<Args>(a)...); }
template <typename... Args>
void Debug(fmt::format_string<Args...> f, Args&&... a) { Log(Level::kDebug, f, std::forward<Args>(a)...); }
template <typename... Args>
void Info(fmt::format_string<Args...> f, Args&&... a) { Log(Level::kInfo, f, std::forward<Args>(a)...); }
template <typename... Args>
void Warn(fmt::format_string<Args...> f, Args&&... a) { Log(Level::kWarn, f, std::forward<Args>(a)...); }
template <typename... Args>
void Error(fmt::format_string<Args...> f, Args&&... a) { Log(Level::kError, f, std::forward<Args>(a)...); }

// Per-call-site throttle state. Lock-free; the first caller in a period wins.
class Throttle {
 public:
  explicit Throttle(double period_s) : period_ns_(static_cast<int64_t>(period_s * 1e9)) {}
  // True when a message may be written now; *suppressed receives the number
  // of messages dropped since the last one that was written.
  bool Allow(int64_t now_ns, uint64_t* suppressed);

 private:
  int64_t period_ns_;
  std::atomic<int64_t> last_ns_{INT64_MIN};
  std::atomic<uint64_t> dropped_{0};
};

// Monotonic time used by the throttle (CLOCK_MONOTONIC, ns).
int64_t MonotonicNowNs();

}  // namespace selene::log

#define SELENE_LOG_THROTTLED(level, period_s, ...)                                      \
  do {                                                                                  \
    static ::selene::log::Throttle selene_throttle_(period_s);                          \
    uint64_t selene_dropped_ = 0;                                                       \
    if (::selene::log::Enabled(level) &&                                                \
        selene_throttle_.Allow(::selene::log::MonotonicNowNs(), &selene_dropped_)) {    \
      std::string selene_msg_ = ::fmt::format(__VA_ARGS__);                             \
      if (selene_dropped_ > 0)                                                          \
        selene_msg_ += ::fmt::format(" ({} similar messages suppressed)", selene_dropped_); \
      ::selene::log::Write(level, selene_msg_);                                         \
    }                                                                                   \
  } while (false)
