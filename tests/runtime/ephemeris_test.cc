// The ephemeris against NASA SVS "Moon phase and libration" 2020 (hourly,
// computed by NASA from the JPL DE ephemerides): sub-solar and sub-Earth
// points over every row.
#include "selene/runtime/ephemeris.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/runtime/sim_time.h"
#include "support.h"

namespace selene {
namespace {

struct Row {
  int64_t tai_ns;
  double slon, slat, elon, elat, dist_km;
};

std::vector<Row> ReadSvsTable() {
  static const std::map<std::string, int> kMonth = {{"Jan", 1}, {"Feb", 2}, {"Mar", 3}, {"Apr", 4},
                                                    {"May", 5}, {"Jun", 6}, {"Jul", 7}, {"Aug", 8},
                                                    {"Sep", 9}, {"Oct", 10}, {"Nov", 11}, {"Dec", 12}};
  std::ifstream in(selene_test::DataFile("ephemeris/nasa_svs_mooninfo_2020.txt"));
  std::vector<Row> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream s(line);
    int day = 0, year = 0;
    std::string mon, hm, ut;
    double phase, age, diam, dist, ra, dec;
    Row r{};
    if (!(s >> day >> mon >> year >> hm >> ut >> phase >> age >> diam >> dist >> ra >> dec >> r.slon >> r.slat >>
          r.elon >> r.elat))
      continue;
    char buf[40];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%s:00Z", year, kMonth.at(mon), day, hm.c_str());
    r.tai_ns = ParseUtcIso8601(buf);
    r.dist_km = dist;
    rows.push_back(r);
  }
  return rows;
}

double LonDiff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d < -180) d += 360;
  return d;
}

struct Stats {
  double max = 0, sum2 = 0;
  int n = 0;
  void Add(double e) {
    max = std::max(max, std::abs(e));
    sum2 += e * e;
    ++n;
  }
  double rms() const { return std::sqrt(sum2 / n); }
};

TEST(Ephemeris, SubSolarAndSubEarthPointsMatchNasaSvs2020) {
  const std::vector<Row> rows = ReadSvsTable();
  ASSERT_GT(rows.size(), 8700u);  // 366 days x 24 hours
  Stats slat, slon, elat, elon, dist;
  for (const Row& r : rows) {
    const MoonEphemeris e = ComputeMoonEphemeris(r.tai_ns);
    slat.Add(e.subsolar_lat_deg - r.slat);
    slon.Add(LonDiff(e.subsolar_lon_deg, r.slon));
    elat.Add(e.subearth_lat_deg - r.elat);
    elon.Add(LonDiff(e.subearth_lon_deg, r.elon));
    // SVS "Dist" is from the Earth's centre to the Moon's centre
    dist.Add(e.earth_distance_km - r.dist_km);
  }
  std::printf("rows %d\n  sub-solar lat: max %.4f rms %.4f deg\n  sub-solar lon: max %.4f rms %.4f deg\n"
              "  sub-Earth lat: max %.4f rms %.4f deg\n  sub-Earth lon: max %.4f rms %.4f deg\n"
              "  Earth distance: max %.1f rms %.1f km\n",
              slat.n, slat.max, slat.rms(), slon.max, slon.rms(), elat.max, elat.rms(), elon.max, elon.rms(),
              dist.max, dist.rms());
  EXPECT_LE(slat.max, 0.05);
  EXPECT_LE(slon.max, 0.1);
  EXPECT_LE(elat.max, 0.05);
  EXPECT_LE(elon.max, 0.1);
  EXPECT_LE(dist.max, 50.0);
}

// At the south pole the Sun's elevation is minus the sub-solar latitude;
// polar day and night (the sign of that elevation) switch at the same times
// as in the table. Near a switch the Sun's latitude moves only ~0.002 deg an
// hour, so the 0.005 deg agreement above becomes a couple of hours.
TEST(Ephemeris, SouthPoleSunElevationAndPolarDayNight) {
  const std::vector<Row> rows = ReadSvsTable();
  double worst = 0;
  std::vector<size_t> ours, svs;  // rows where day and night switch
  bool prev_ours = false, prev_svs = false;
  for (size_t k = 0; k < rows.size(); ++k) {
    const MoonEphemeris e = ComputeMoonEphemeris(rows[k].tai_ns);
    const Horizontal h = SiteHorizontal(e.sun_km, -90.0, 0.0, 0.0);
    const double svs_elevation = -rows[k].slat;  // elevation at the pole, from the table
    worst = std::max(worst, std::abs(h.elevation_deg - svs_elevation));
    const bool day_ours = h.elevation_deg > 0, day_svs = svs_elevation > 0;
    if (k > 0 && day_ours != prev_ours) ours.push_back(k);
    if (k > 0 && day_svs != prev_svs) svs.push_back(k);
    prev_ours = day_ours;
    prev_svs = day_svs;
  }
  std::printf("south pole: worst elevation difference %.4f deg; %zu day/night switches (SVS %zu)\n", worst,
              ours.size(), svs.size());
  // the site is 1737.4 km from the centre: parallax of the Sun ~0.0007 deg
  EXPECT_LE(worst, 0.05);
  ASSERT_EQ(ours.size(), svs.size());
  ASSERT_GE(svs.size(), 2u);  // the Sun crosses the lunar equator twice a year
  for (size_t k = 0; k < svs.size(); ++k) {
    std::printf("  switch %zu: %s (SVS %s)\n", k, FormatUtcIso8601(rows[ours[k]].tai_ns).c_str(),
                FormatUtcIso8601(rows[svs[k]].tai_ns).c_str());
    EXPECT_LE(std::abs(static_cast<long>(ours[k]) - static_cast<long>(svs[k])), 3) << "hours apart, switch " << k;
  }
}

// Published lunar eclipses (NASA eclipse catalogue): the total eclipse of
// 2019-01-21 (greatest 05:12 UTC) and the penumbral one of 2020-01-10
// (greatest 19:10 UTC, penumbral magnitude 0.90).
TEST(Ephemeris, EarthEclipsesTheSunAtPublishedLunarEclipses) {
  const Vec3 centre{0, 0, 0};
  const auto fraction = [&](const char* utc) {
    const MoonEphemeris e = ComputeMoonEphemeris(ParseUtcIso8601(utc));
    return SunFractionNotEclipsed(centre, e.sun_km, e.earth_km);
  };
  EXPECT_DOUBLE_EQ(fraction("2019-01-21T05:12:00Z"), 0.0);
  EXPECT_DOUBLE_EQ(fraction("2019-01-20T23:00:00Z"), 1.0);
  const double penumbral = fraction("2020-01-10T19:10:00Z");
  EXPECT_GT(penumbral, 0.0);
  EXPECT_LT(penumbral, 1.0);
  EXPECT_DOUBLE_EQ(fraction("2020-01-10T12:00:00Z"), 1.0);
  EXPECT_DOUBLE_EQ(fraction("2020-06-01T00:00:00Z"), 1.0);
}

TEST(Ephemeris, SiteGeometry) {
  // a target straight above the site is at elevation 90; one due north on
  // the horizon of an equatorial site is at azimuth 0
  const Horizontal up = SiteHorizontal({kMoonRadiusKm + 100, 0, 0}, 0, 0, 0);
  EXPECT_NEAR(up.elevation_deg, 90, 1e-9);
  EXPECT_NEAR(up.distance_km, 100, 1e-9);
  const Horizontal north = SiteHorizontal({kMoonRadiusKm, 0, 1e6}, 0, 0, 0);
  EXPECT_NEAR(north.azimuth_deg, 0, 1e-9);
  EXPECT_NEAR(north.elevation_deg, 0, 1e-3);
  const Horizontal east = SiteHorizontal({kMoonRadiusKm, 1e6, 0}, 0, 0, 0);
  EXPECT_NEAR(east.azimuth_deg, 90, 1e-9);
}

TEST(Ephemeris, BadInputIsAClearError) {
  try {
    ComputeMoonEphemeris(ParseUtcIso8601("2101-06-01T00:00:00Z"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "ephemeris: 2101-06-01T00:00:00.000Z is outside the supported range 1950-01-01 .. 2100-12-31 UTC");
  }
  EXPECT_NO_THROW(ComputeMoonEphemeris(ParseUtcIso8601("1950-01-01T00:00:00Z")));
  try {
    SiteHorizontal({1, 0, 0}, 95, 0, 0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "site latitude 95 is off the body: expected -90..90 deg");
  }
  EXPECT_THROW(SiteHorizontal({1, 0, 0}, 0, 0, -30000), Error);
}

}  // namespace
}  // namespace selene
