#include "selene/runtime/sim_time.h"

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene {
namespace {

// J2000.0 is JD 2451545.0 TT = 2000-01-01T11:58:55.816 UTC (IAU; TAI-UTC was
// 32 s, TT-TAI is 32.184 s).
TEST(SimTime, J2000IsJulianDate2451545) {
  const int64_t t = ParseUtcIso8601("2000-01-01T11:58:55.816Z");
  EXPECT_EQ(t, kJ2000TaiNs);
  EXPECT_DOUBLE_EQ(TtSecondsSinceJ2000(t), 0.0);
  EXPECT_DOUBLE_EQ(JulianDateTt(t), 2451545.0);
}

// 2026-01-01T00:00:00 UTC is JD 2461041.5 (UTC); TT is 37 + 32.184 s ahead.
TEST(SimTime, JulianDateOf2026) {
  const int64_t t = ParseUtcIso8601("2026-01-01T00:00:00Z");
  EXPECT_NEAR(JulianDateTt(t), 2461041.5 + 69.184 / 86400.0, 1e-9);
}

TEST(SimTime, TaiMinusUtcFollowsBulletinC) {
  EXPECT_EQ(TaiMinusUtcAtUtc(63072000), 10);  // 1972-01-01
  EXPECT_EQ(TaiMinusUtcAtUtc(1483228800 - 1), 36);  // 2016-12-31T23:59:59
  EXPECT_EQ(TaiMinusUtcAtUtc(1483228800), 37);      // 2017-01-01
  EXPECT_THROW(TaiMinusUtcAtUtc(0), Error);  // 1970: not a whole-second offset
  // before 1972: the documented approximation, 0 at the TAI epoch 1958
  EXPECT_EQ(TaiMinusUtcNs(-378691200LL * kNsPerS), 0);
  EXPECT_EQ(TaiMinusUtcNs(-631152000LL * kNsPerS), -3'000'000'000);
  EXPECT_NEAR(static_cast<double>(TaiMinusUtcNs(0)), 8.57e9, 0.01e9);  // 1970, true value 8.0 s
  EXPECT_THROW(TaiMinusUtcNs(-631152001LL * kNsPerS), Error);
}

TEST(SimTime, LeapSecondIsOneRealSecond) {
  const int64_t before = ParseUtcIso8601("2016-12-31T23:59:59Z");
  const int64_t leap = ParseUtcIso8601("2016-12-31T23:59:60Z");
  const int64_t after = ParseUtcIso8601("2017-01-01T00:00:00Z");
  EXPECT_EQ(leap - before, kNsPerS);
  EXPECT_EQ(after - before, 2 * kNsPerS);
  EXPECT_EQ(FormatUtcIso8601(leap + 500'000'000), "2016-12-31T23:59:60.500Z");
  EXPECT_EQ(FormatUtcIso8601(after), "2017-01-01T00:00:00.000Z");
  EXPECT_EQ(FormatUtcIso8601(before), "2016-12-31T23:59:59.000Z");
  // Not a leap-second day.
  EXPECT_THROW(ParseUtcIso8601("2016-12-30T23:59:60Z"), Error);
}

TEST(SimTime, ParsesOffsetsFractionsAndDates) {
  const int64_t z = ParseUtcIso8601("2026-01-01T00:00:00Z");
  EXPECT_EQ(ParseUtcIso8601("2026-01-01T02:30:00+02:30"), z);
  EXPECT_EQ(ParseUtcIso8601("2025-12-31T19:00:00-05:00"), z);
  EXPECT_EQ(ParseUtcIso8601("2026-01-01"), z);
  EXPECT_EQ(ParseUtcIso8601("2026-01-01 00:00:00.25Z") - z, 250'000'000);
  EXPECT_EQ(ParseUtcIso8601("2026-01-01T00:00:00.000000001Z") - z, 1);
  EXPECT_EQ(FormatUtcIso8601(z + 1234 * 1'000'000), "2026-01-01T00:00:01.234Z");
}

TEST(SimTime, RoundTripsBefore1972) {
  for (const char* t : {"1950-01-01T00:00:00.000Z", "1969-07-20T20:17:40.000Z", "1971-12-31T23:59:59.000Z"}) {
    EXPECT_EQ(FormatUtcIso8601(ParseUtcIso8601(t)), t);
  }
  // across the 1972 switch to whole leap seconds, 1 s apart in UTC
  EXPECT_NEAR(static_cast<double>(ParseUtcIso8601("1972-01-01T00:00:00Z") -
                                  ParseUtcIso8601("1971-12-31T23:59:59Z")),
              1e9, 1e6);
}

TEST(SimTime, RoundTripsAcrossManyInstants) {
  int64_t t = ParseUtcIso8601("1990-06-15T12:34:56Z");
  for (int i = 0; i < 500; ++i, t += 86'400'123'000'000LL / 7) {
    const int64_t ms = t / 1'000'000 * 1'000'000;
    EXPECT_EQ(ParseUtcIso8601(FormatUtcIso8601(ms)), ms) << FormatUtcIso8601(ms);
  }
}

TEST(SimTime, RejectsBadTextWithTheText) {
  for (const char* bad : {"", "2026", "2026-13-01T00:00:00Z", "2026-02-29T00:00:00Z", "2026-01-01T24:00:00Z",
                          "2026-01-01T00:00:00", "2026-01-01T00:00:00Zjunk", "1949-07-20T20:17:40Z",
                          "2026-01-01T00:00:00.Z"}) {
    try {
      ParseUtcIso8601(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("UTC"), std::string::npos) << e.what();
    }
  }
  try {
    ParseUtcIso8601("2026-01-01T00:00:00");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'2026-01-01T00:00:00'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("zone"), std::string::npos) << e.what();
  }
}

// Found by the scenario_fuzz target (UBSan): a year such as 6499 in
// time.epoch_utc overflowed the int64 nanoseconds (signed overflow).
TEST(SimTime, YearsBeyondInt64NanosecondsAreRejected) {
  EXPECT_GT(ParseUtcIso8601("2261-12-31T23:59:59.999999999Z"), ParseUtcIso8601("2261-01-01T00:00:00Z"));
  for (const char* late : {"2262-01-01T00:00:00Z", "6499-01-01T00:00:00Z", "9999-12-31T23:59:59Z"}) {
    try {
      ParseUtcIso8601(late);
      ADD_FAILURE() << "accepted '" << late << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("after 2261"), std::string::npos) << e.what();
    }
  }
}

TEST(SimTime, StepMustBeWholeNanoseconds) {
  EXPECT_EQ(StepNsFromSeconds(0.01), 10'000'000);
  EXPECT_EQ(StepNsFromSeconds(1e-3), 1'000'000);
  EXPECT_THROW(StepNsFromSeconds(1.0 / 1024), Error);  // 976562.5 ns
  EXPECT_THROW(StepNsFromSeconds(0.0), Error);
  EXPECT_THROW(StepNsFromSeconds(1e-10), Error);
}

TEST(SimClock, TicksMapToTimeAndUtc) {
  const SimClock clock(StepNsFromSeconds(0.01), ParseUtcIso8601("2026-01-01T00:00:00Z"));
  EXPECT_EQ(clock.ElapsedNs(150), 1'500'000'000);
  EXPECT_DOUBLE_EQ(clock.ElapsedS(150), 1.5);
  EXPECT_EQ(clock.TicksIn(60.0), 6000);
  EXPECT_EQ(clock.UtcIso8601(8'640'000), "2026-01-02T00:00:00.000Z");
  EXPECT_NEAR(clock.JulianDateTt(8'640'000) - clock.JulianDateTt(0), 1.0, 1e-9);
  EXPECT_THROW(SimClock(0, 0), Error);
  EXPECT_THROW(clock.TicksIn(-1.0), Error);
}

}  // namespace
}  // namespace selene
