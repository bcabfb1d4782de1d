// Simulation time: integer ticks of a fixed step, and the UTC epoch of tick 0.
//
// Time scales. Inside Selene an instant is an int64 count of nanoseconds on
// the TAI scale, counted like POSIX time ("TAI ns"): tai_ns = posix_utc_ns +
// (TAI - UTC) * 1e9. TAI is continuous, so tick arithmetic never meets a leap
// second; UTC labels (ISO 8601) are produced and parsed only at the edges.
// TT = TAI + 32.184 s, and J2000.0 is JD 2451545.0 TT
// (= 2000-01-01T11:58:55.816 UTC). Leap seconds from IERS Bulletin C
// (TAI - UTC = 10 s on 1972-01-01 up to 37 s since 2017-01-01). Before
// 1972 UTC ran with fractional, drifting offsets; from 1950 to 1972 Selene
// takes TAI - UTC piecewise linear through -3.0 s on 1950-01-01 (Delta T of
// 29.15 s minus 32.184 s), 0 s on 1958-01-01 (the TAI epoch) and 10 s on
// 1972-01-01 -- within about 1 s of the true offsets, which moves the Moon
// by under 0.0002 deg of rotation. Instants before 1950 are rejected.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace selene {

inline constexpr int64_t kNsPerS = 1'000'000'000;
inline constexpr double kSecondsPerDay = 86400.0;
// TT - TAI, exact by definition.
inline constexpr int64_t kTtMinusTaiNs = 32'184'000'000;
// J2000.0 (2000-01-01T12:00:00 TT) on the TAI-ns scale used here.
inline constexpr int64_t kJ2000TaiNs = 946'728'000 * kNsPerS - kTtMinusTaiNs;
inline constexpr double kJdJ2000 = 2451545.0;

// TAI - UTC in whole seconds at the UTC instant posix_utc_s (POSIX seconds).
// Throws selene::Error before 1972-01-01.
int TaiMinusUtcAtUtc(int64_t posix_utc_s);
// TAI - UTC in ns at a UTC instant (POSIX ns), 1950 onwards (approximate
// before 1972, see above). Throws selene::Error before 1950-01-01.
int64_t TaiMinusUtcNs(int64_t posix_utc_ns);

// Parses an ISO 8601 / RFC 3339 UTC instant: YYYY-MM-DDTHH:MM:SS[.fff...]
// followed by Z or a numeric offset (+HH:MM); a space may stand for the T,
// and a bare date means midnight UTC. A :60 second is accepted on the days
// that carried a leap second. Returns TAI ns. Throws selene::Error with the
// text and what was expected.
int64_t ParseUtcIso8601(std::string_view text);

// Formats a TAI-ns instant as a UTC label with millisecond precision,
// e.g. "2026-01-01T00:00:00.000Z"; a leap second reads as ...:60.xxxZ.
std::string FormatUtcIso8601(int64_t tai_ns);

// Julian date on the TT scale. The double carries ~40 us of resolution at
// current epochs; for precise work use TtSecondsSinceJ2000.
double JulianDateTt(int64_t tai_ns);
// Seconds of TT elapsed since J2000.0 (2000-01-01T12:00:00 TT).
double TtSecondsSinceJ2000(int64_t tai_ns);

// Converts a step length in seconds to whole nanoseconds; throws
// selene::Error if it is not positive or not a whole number of ns.
int64_t StepNsFromSeconds(double step_s);

// The simulation clock: tick n is at n * dt after the epoch.
class SimClock {
 public:
  SimClock(int64_t dt_ns, int64_t epoch_tai_ns);

  int64_t dt_ns() const { return dt_ns_; }
  double dt_s() const { return static_cast<double>(dt_ns_) * 1e-9; }
  int64_t epoch_tai_ns() const { return epoch_tai_ns_; }

  // Elapsed simulation time of a tick.
  int64_t ElapsedNs(int64_t tick) const { return tick * dt_ns_; }
  double ElapsedS(int64_t tick) const { return static_cast<double>(ElapsedNs(tick)) * 1e-9; }
  // Number of whole ticks in a duration (rounded to nearest).
  int64_t TicksIn(double duration_s) const;

  int64_t TaiNs(int64_t tick) const { return epoch_tai_ns_ + ElapsedNs(tick); }
  std::string UtcIso8601(int64_t tick) const { return FormatUtcIso8601(TaiNs(tick)); }
  double JulianDateTt(int64_t tick) const { return selene::JulianDateTt(TaiNs(tick)); }
  double TtSecondsSinceJ2000(int64_t tick) const { return selene::TtSecondsSinceJ2000(TaiNs(tick)); }

 private:
  int64_t dt_ns_;
  int64_t epoch_tai_ns_;
};

}  // namespace selene
