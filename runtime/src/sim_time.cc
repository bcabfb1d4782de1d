#include "selene/runtime/sim_time.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene {
namespace {

struct LeapEntry {
  int year, month;  // first day (UTC) from which tai_minus_utc applies
  int tai_minus_utc;
};

// IERS Bulletin C: dates from which TAI - UTC takes the given value.
constexpr std::array<LeapEntry, 28> kLeapTable{{
    {1972, 1, 10}, {1972, 7, 11}, {1973, 1, 12}, {1974, 1, 13}, {1975, 1, 14},
    {1976, 1, 15}, {1977, 1, 16}, {1978, 1, 17}, {1979, 1, 18}, {1980, 1, 19},
    {1981, 7, 20}, {1982, 7, 21}, {1983, 7, 22}, {1985, 7, 23}, {1988, 1, 24},
    {1990, 1, 25}, {1991, 1, 26}, {1992, 7, 27}, {1993, 7, 28}, {1994, 7, 29},
    {1996, 1, 30}, {1997, 7, 31}, {1999, 1, 32}, {2006, 1, 33}, {2009, 1, 34},
    {2012, 7, 35}, {2015, 7, 36}, {2017, 1, 37},
}};

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's
// days_from_civil algorithm).
constexpr int64_t DaysFromCivil(int64_t y, int m, int d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const int64_t yoe = y - era * 400;
  const int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

struct Civil {
  int64_t year;
  int month, day;
};

constexpr Civil CivilFromDays(int64_t z) {
  z += 719468;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const int64_t doe = z - era * 146097;
  const int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const int64_t y = yoe + era * 400;
  const int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const int64_t mp = (5 * doy + 2) / 153;
  const int d = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  const int m = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  return {y + (m <= 2), m, d};
}

constexpr int64_t LeapPosixS(const LeapEntry& e) { return DaysFromCivil(e.year, e.month, 1) * 86400; }

constexpr int DaysInMonth(int64_t y, int m) {
  constexpr int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : kDays[m - 1];
}

// True when the UTC day that starts at posix_day_s ends with a leap second.
bool DayEndsWithLeapSecond(int64_t posix_day_s) {
  for (size_t i = 1; i < kLeapTable.size(); ++i) {
    if (LeapPosixS(kLeapTable[i]) == posix_day_s + 86400) return true;
  }
  return false;
}

// Small cursor for the ISO 8601 parser.
class Cursor {
 public:
  explicit Cursor(std::string_view s) : s_(s) {}
  bool Done() const { return i_ >= s_.size(); }
  char Peek() const { return Done() ? '\0' : s_[i_]; }
  bool Eat(char c) {
    if (Peek() != c) return false;
    ++i_;
    return true;
  }
  bool Digits(int count, int* out) {
    if (i_ + count > s_.size()) return false;
    int v = 0;
    for (int k = 0; k < count; ++k) {
      const char c = s_[i_ + k];
      if (c < '0' || c > '9') return false;
      v = v * 10 + (c - '0');
    }
    i_ += count;
    *out = v;
    return true;
  }
  size_t pos() const { return i_; }
  void Advance() { ++i_; }

 private:
  std::string_view s_;
  size_t i_ = 0;
};

}  // namespace

int TaiMinusUtcAtUtc(int64_t posix_utc_s) {
  SELENE_THROW_UNLESS(posix_utc_s >= LeapPosixS(kLeapTable.front()),
                      "UTC instants before 1972-01-01 are not supported (no fixed TAI-UTC offset)");
  int value = kLeapTable.front().tai_minus_utc;
  for (const auto& e : kLeapTable) {
    if (posix_utc_s >= LeapPosixS(e)) value = e.tai_minus_utc;
  }
  return value;
}

namespace {
constexpr int64_t k1950PosixS = -631152000;  // 1950-01-01T00:00:00
constexpr int64_t k1958PosixS = -378691200;  // 1958-01-01T00:00:00
constexpr int64_t k1972PosixS = 63072000;    // 1972-01-01T00:00:00
}  // namespace

int64_t TaiMinusUtcNs(int64_t posix_utc_ns) {
  const int64_t s = posix_utc_ns / kNsPerS;
  if (s >= k1972PosixS) return static_cast<int64_t>(TaiMinusUtcAtUtc(s)) * kNsPerS;
  SELENE_THROW_UNLESS(s >= k1950PosixS, "UTC instants before 1950-01-01 are not supported");
  // piecewise linear through (1950, -3.0 s), (1958, 0 s), (1972, 10 s)
  const double t = static_cast<double>(posix_utc_ns) * 1e-9;
  const double v = t < k1958PosixS
                       ? -3.0 * (k1958PosixS - t) / static_cast<double>(k1958PosixS - k1950PosixS)
                       : 10.0 * (t - k1958PosixS) / static_cast<double>(k1972PosixS - k1958PosixS);
  return static_cast<int64_t>(std::llround(v * 1e9));
}

int64_t ParseUtcIso8601(std::string_view text) {
  const auto fail = [&](std::string_view what) {
    throw Error(fmt::format("invalid UTC time '{}': {} (expected ISO 8601 like 2026-01-01T00:00:00Z)",
                            text, what));
  };
  Cursor c(text);
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!c.Digits(4, &year) || !c.Eat('-') || !c.Digits(2, &month) || !c.Eat('-') || !c.Digits(2, &day))
    fail("the date must be YYYY-MM-DD");
  if (month < 1 || month > 12) fail("month out of range 01..12");
  if (day < 1 || day > DaysInMonth(year, month)) fail("day out of range for the month");
  // int64 nanoseconds since 1970 end in April 2262
  if (year > 2261) fail("instants after 2261 are not supported");
  int64_t frac_ns = 0;
  int offset_s = 0;
  if (!c.Done()) {
    if (!c.Eat('T') && !c.Eat('t') && !c.Eat(' ')) fail("expected 'T' between date and time");
    if (!c.Digits(2, &hour) || !c.Eat(':') || !c.Digits(2, &minute) || !c.Eat(':') || !c.Digits(2, &second))
      fail("the time must be HH:MM:SS");
    if (hour > 23 || minute > 59 || second > 60) fail("time of day out of range");
    if (c.Eat('.') || c.Eat(',')) {
      int digits = 0;
      int64_t scale = 100'000'000;
      while (c.Peek() >= '0' && c.Peek() <= '9') {
        frac_ns += (c.Peek() - '0') * scale;
        scale /= 10;
        c.Advance();
        ++digits;
      }
      if (digits == 0) fail("a decimal point must be followed by digits");
    }
    if (c.Eat('Z') || c.Eat('z')) {
      // UTC
    } else if (c.Peek() == '+' || c.Peek() == '-') {
      const int sign = c.Peek() == '-' ? -1 : 1;
      c.Advance();
      int oh = 0, om = 0;
      if (!c.Digits(2, &oh)) fail("the offset must be +HH:MM");
      c.Eat(':');
      if (!c.Digits(2, &om)) fail("the offset must be +HH:MM");
      if (oh > 23 || om > 59) fail("offset out of range");
      offset_s = sign * (oh * 3600 + om * 60);
    } else {
      fail("a time needs a zone: 'Z' or an offset like +00:00");
    }
  }
  if (!c.Done()) fail("unexpected text after the time");

  const int64_t day_s = DaysFromCivil(year, month, day) * 86400;
  // Leap second label: the instant is one second after 23:59:59 of that day,
  // and the offset in force is the one before the leap.
  const bool leap_label = second == 60;
  if (leap_label) {
    if (hour != 23 || minute != 59 || offset_s != 0 || !DayEndsWithLeapSecond(day_s))
      fail("second 60 is valid only at 23:59:60Z on a day that ended with a leap second");
    second = 59;
  }
  const int64_t posix_s = day_s + hour * 3600 + minute * 60 + second - offset_s;
  if (posix_s < k1950PosixS) fail("instants before 1950-01-01 are not supported");
  const int64_t posix_ns = posix_s * kNsPerS + frac_ns;
  return posix_ns + TaiMinusUtcNs(posix_ns) + (leap_label ? kNsPerS : 0);
}

std::string FormatUtcIso8601(int64_t tai_ns) {
  // floor division to whole TAI seconds
  int64_t tai_s = tai_ns / kNsPerS;
  int64_t sub_ns = tai_ns % kNsPerS;
  if (sub_ns < 0) {
    sub_ns += kNsPerS;
    --tai_s;
  }
  // Find the offset in force: the leap entry k applies from TAI second
  // LeapPosixS(k) + offset(k); the second before that is the leap second.
  int offset = kLeapTable.front().tai_minus_utc;
  bool in_leap_second = false;
  if (tai_s < LeapPosixS(kLeapTable.front()) + offset) {
    // before 1972: invert the smooth offset by fixed-point iteration
    int64_t posix_ns = tai_ns;
    for (int k = 0; k < 3; ++k) posix_ns = tai_ns - TaiMinusUtcNs(std::max(posix_ns, k1950PosixS * kNsPerS));
    SELENE_THROW_UNLESS(posix_ns >= k1950PosixS * kNsPerS, "TAI instant before 1950-01-01 UTC cannot be written as UTC");
    int64_t ps = posix_ns / kNsPerS, sub = posix_ns % kNsPerS;
    if (sub < 0) {
      sub += kNsPerS;
      --ps;
    }
    int64_t d = ps / 86400, sec = ps % 86400;
    if (sec < 0) {
      sec += 86400;
      --d;
    }
    const Civil c = CivilFromDays(d);
    return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}.{:03d}Z", c.year, c.month, c.day, sec / 3600,
                       sec / 60 % 60, sec % 60, sub / 1'000'000);
  }
  for (size_t i = 0; i < kLeapTable.size(); ++i) {
    const int64_t start_tai = LeapPosixS(kLeapTable[i]) + kLeapTable[i].tai_minus_utc;
    if (tai_s >= start_tai) {
      offset = kLeapTable[i].tai_minus_utc;
      in_leap_second = false;
    } else if (tai_s == start_tai - 1 && i > 0) {
      in_leap_second = true;
    }
  }
  int64_t posix_s = tai_s - offset;
  if (in_leap_second) posix_s -= 1;  // label the extra second as 23:59:60
  int64_t days = posix_s / 86400;
  int64_t sod = posix_s % 86400;
  if (sod < 0) {
    sod += 86400;
    --days;
  }
  const Civil civil = CivilFromDays(days);
  const int hh = static_cast<int>(sod / 3600), mm = static_cast<int>(sod / 60 % 60);
  const int ss = static_cast<int>(sod % 60) + (in_leap_second ? 1 : 0);
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}.{:03d}Z", civil.year, civil.month, civil.day,
                     hh, mm, ss, static_cast<int>(sub_ns / 1'000'000));
}

double TtSecondsSinceJ2000(int64_t tai_ns) {
  // Exact integer difference first, then one rounding to double.
  return static_cast<double>(tai_ns - kJ2000TaiNs) * 1e-9;
}

double JulianDateTt(int64_t tai_ns) { return kJdJ2000 + TtSecondsSinceJ2000(tai_ns) / kSecondsPerDay; }

int64_t StepNsFromSeconds(double step_s) {
  SELENE_THROW_UNLESS(std::isfinite(step_s) && step_s > 0.0, "step must be positive, got {} s", step_s);
  const double ns = step_s * 1e9;
  const double rounded = std::round(ns);
  SELENE_THROW_UNLESS(std::abs(ns - rounded) <= 1e-3 && rounded >= 1.0,
                      "step {} s is not a whole number of nanoseconds", step_s);
  return static_cast<int64_t>(rounded);
}

SimClock::SimClock(int64_t dt_ns, int64_t epoch_tai_ns) : dt_ns_(dt_ns), epoch_tai_ns_(epoch_tai_ns) {
  SELENE_THROW_UNLESS(dt_ns > 0, "simulation step must be positive, got {} ns", dt_ns);
}

int64_t SimClock::TicksIn(double duration_s) const {
  SELENE_THROW_UNLESS(std::isfinite(duration_s) && duration_s >= 0.0, "duration must be >= 0, got {} s",
                      duration_s);
  return static_cast<int64_t>(std::llround(duration_s * 1e9 / static_cast<double>(dt_ns_)));
}

}  // namespace selene
