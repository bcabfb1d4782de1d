#include "selene/runtime/ephemeris.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/runtime/sim_time.h"

namespace selene {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kAuKm = 149597870.7;
constexpr double kLightKmS = 299792.458;
constexpr double kObliquityJ2000Deg = 23.4392911;  // IAU 1980, at J2000

double Sin(double deg) { return std::sin(deg * kDeg); }
double Cos(double deg) { return std::cos(deg * kDeg); }

// Meeus Table 47.A: multiples of D, M, M', F; coefficients of sin (longitude,
// 1e-6 deg) and cos (distance, 1e-3 km).
struct LrTerm {
  signed char d, m, mp, f;
  int l, r;
};
constexpr LrTerm kLr[] = {
    {0, 0, 1, 0, 6288774, -20905355}, {2, 0, -1, 0, 1274027, -3699111}, {2, 0, 0, 0, 658314, -2955968},
    {0, 0, 2, 0, 213618, -569925},    {0, 1, 0, 0, -185116, 48888},     {0, 0, 0, 2, -114332, -3149},
    {2, 0, -2, 0, 58793, 246158},     {2, -1, -1, 0, 57066, -152138},   {2, 0, 1, 0, 53322, -170733},
    {2, -1, 0, 0, 45758, -204586},    {0, 1, -1, 0, -40923, -129620},   {1, 0, 0, 0, -34720, 108743},
    {0, 1, 1, 0, -30383, 104755},     {2, 0, 0, -2, 15327, 10321},      {0, 0, 1, 2, -12528, 0},
    {0, 0, 1, -2, 10980, 79661},      {4, 0, -1, 0, 10675, -34782},     {0, 0, 3, 0, 10034, -23210},
    {4, 0, -2, 0, 8548, -21636},      {2, 1, -1, 0, -7888, 24208},      {2, 1, 0, 0, -6766, 30824},
    {1, 0, -1, 0, -5163, -8379},      {1, 1, 0, 0, 4987, -16675},       {2, -1, 1, 0, 4036, -12831},
    {2, 0, 2, 0, 3994, -10445},       {4, 0, 0, 0, 3861, -11650},       {2, 0, -3, 0, 3665, 14403},
    {0, 1, -2, 0, -2689, -7003},      {2, 0, -1, 2, -2602, 0},          {2, -1, -2, 0, 2390, 10056},
    {1, 0, 1, 0, -2348, 6322},        {2, -2, 0, 0, 2236, -9884},       {0, 1, 2, 0, -2120, 5751},
    {0, 2, 0, 0, -2069, 0},           {2, -2, -1, 0, 2048, -4950},      {2, 0, 1, -2, -1773, 4130},
    {2, 0, 0, 2, -1595, 0},           {4, -1, -1, 0, 1215, -3958},      {0, 0, 2, 2, -1110, 0},
    {3, 0, -1, 0, -892, 3258},        {2, 1, 1, 0, -810, 2616},         {4, -1, -2, 0, 759, -1897},
    {0, 2, -1, 0, -713, -2117},       {2, 2, -1, 0, -700, 2354},        {2, 1, -2, 0, 691, 0},
    {2, -1, 0, -2, 596, 0},           {4, 0, 1, 0, 549, -1423},         {0, 0, 4, 0, 537, -1117},
    {4, -1, 0, 0, 520, -1571},        {1, 0, -2, 0, -487, -1739},       {2, 1, 0, -2, -399, 0},
    {0, 0, 2, -2, -381, -4421},       {1, 1, 1, 0, 351, 0},             {3, 0, -2, 0, -340, 0},
    {4, 0, -3, 0, 330, 0},            {2, -1, 2, 0, 327, 0},            {0, 2, 1, 0, -323, 1165},
    {1, 1, -1, 0, 299, 0},            {2, 0, 3, 0, 294, 0},             {2, 0, -1, -2, 0, 8752},
};

// Meeus Table 47.B: latitude, 1e-6 deg.
struct BTerm {
  signed char d, m, mp, f;
  int b;
};
constexpr BTerm kB[] = {
    {0, 0, 0, 1, 5128122}, {0, 0, 1, 1, 280602}, {0, 0, 1, -1, 277693}, {2, 0, 0, -1, 173237},
    {2, 0, -1, 1, 55413},  {2, 0, -1, -1, 46271}, {2, 0, 0, 1, 32573},   {0, 0, 2, 1, 17198},
    {2, 0, 1, -1, 9266},   {0, 0, 2, -1, 8822},   {2, -1, 0, -1, 8216},  {2, 0, -2, -1, 4324},
    {2, 0, 1, 1, 4200},    {2, 1, 0, -1, -3359},  {2, -1, -1, 1, 2463},  {2, -1, 0, 1, 2211},
    {2, -1, -1, -1, 2065}, {0, 1, -1, -1, -1870}, {4, 0, -1, -1, 1828},  {0, 1, 0, 1, -1794},
    {0, 0, 0, 3, -1749},   {0, 1, -1, 1, -1565},  {1, 0, 0, 1, -1491},   {0, 1, 1, 1, -1475},
    {0, 1, 1, -1, -1410},  {0, 1, 0, -1, -1344},  {1, 0, 0, -1, -1335},  {0, 0, 3, 1, 1107},
    {4, 0, 0, -1, 1021},   {4, 0, -1, 1, 833},    {0, 0, 1, -3, 777},    {4, 0, -2, 1, 671},
    {2, 0, 0, -3, 607},    {2, 0, 2, -1, 596},    {2, -1, 1, -1, 491},   {2, 0, -2, 1, -451},
    {0, 0, 3, -1, 439},    {2, 0, 2, 1, 422},     {2, 0, -3, -1, 421},   {2, 1, -1, 1, -366},
    {2, 1, 0, 1, -351},    {4, 0, 0, 1, 331},     {2, -1, 1, 1, 315},    {2, -2, 0, -1, 302},
    {0, 0, 1, 3, -283},    {2, 1, 1, -1, -229},   {1, 1, 0, -1, 223},    {1, 1, 0, 1, 223},
    {0, 1, -2, -1, -220},  {2, 1, -1, -1, -220},  {1, 0, 1, 1, -185},    {2, -1, -2, -1, 181},
    {0, 1, 2, 1, -177},    {4, 0, -2, -1, 176},   {4, -1, -1, -1, 166},  {1, 0, 1, -1, -164},
    {4, 0, 1, -1, 132},    {1, 0, -1, -1, -119},  {4, -1, 0, -1, 115},   {2, -2, 0, 1, 107},
};

// Ecliptic (J2000) longitude/latitude (deg) and distance to equatorial J2000.
Vec3 EclipticToEquatorial(double lon_deg, double lat_deg, double dist) {
  const double x = dist * Cos(lat_deg) * Cos(lon_deg), y = dist * Cos(lat_deg) * Sin(lon_deg), z = dist * Sin(lat_deg);
  const double ce = Cos(kObliquityJ2000Deg), se = Sin(kObliquityJ2000Deg);
  return {x, ce * y - se * z, se * y + ce * z};
}

// Meeus's correction from the mean equinox of date to J2000 in longitude
// (ch. 25: -0.01397 deg per year from 2000).
double ToJ2000Longitude(double lon_of_date_deg, double t_centuries) {
  return lon_of_date_deg - 1.397 * t_centuries;
}

// Geocentric Sun, equatorial J2000, km (Meeus ch. 25).
Vec3 SunGeocentric(double t) {
  const double l0 = 280.46646 + 36000.76983 * t + 0.0003032 * t * t;
  const double m = 357.52911 + 35999.05029 * t - 0.0001537 * t * t;
  const double e = 0.016708634 - 0.000042037 * t - 0.0000001267 * t * t;
  const double c = (1.914602 - 0.004817 * t - 0.000014 * t * t) * Sin(m) + (0.019993 - 0.000101 * t) * Sin(2 * m) +
                   0.000289 * Sin(3 * m);
  const double lon = l0 + c, nu = m + c;
  const double r_au = 1.000001018 * (1 - e * e) / (1 + e * Cos(nu));
  return EclipticToEquatorial(ToJ2000Longitude(lon, t), 0.0, r_au * kAuKm);
}

// Geocentric Moon, equatorial J2000, km (Meeus ch. 47).
Vec3 MoonGeocentric(double t) {
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t;
  const double lp = 218.3164477 + 481267.88123421 * t - 0.0015786 * t2 + t3 / 538841 - t4 / 65194000;
  const double d = 297.8501921 + 445267.1114034 * t - 0.0018819 * t2 + t3 / 545868 - t4 / 113065000;
  const double m = 357.5291092 + 35999.0502909 * t - 0.0001536 * t2 + t3 / 24490000;
  const double mp = 134.9633964 + 477198.8675055 * t + 0.0087414 * t2 + t3 / 69699 - t4 / 14712000;
  const double f = 93.2720950 + 483202.0175233 * t - 0.0036539 * t2 - t3 / 3526000 + t4 / 863310000;
  const double a1 = 119.75 + 131.849 * t, a2 = 53.09 + 479264.290 * t, a3 = 313.45 + 481266.484 * t;
  const double ecc = 1 - 0.002516 * t - 0.0000074 * t2;  // Earth's eccentricity factor on M terms
  double sl = 0, sr = 0, sb = 0;
  for (const LrTerm& k : kLr) {
    const double arg = k.d * d + k.m * m + k.mp * mp + k.f * f;
    const double w = k.m == 0 ? 1.0 : (k.m == 1 || k.m == -1) ? ecc : ecc * ecc;
    sl += w * k.l * Sin(arg);
    sr += w * k.r * Cos(arg);
  }
  for (const BTerm& k : kB) {
    const double arg = k.d * d + k.m * m + k.mp * mp + k.f * f;
    const double w = k.m == 0 ? 1.0 : (k.m == 1 || k.m == -1) ? ecc : ecc * ecc;
    sb += w * k.b * Sin(arg);
  }
  // additive terms (Venus, Jupiter, flattening of the Earth)
  sl += 3958 * Sin(a1) + 1962 * Sin(lp - f) + 318 * Sin(a2);
  sb += -2235 * Sin(lp) + 382 * Sin(a3) + 175 * Sin(a1 - f) + 175 * Sin(a1 + f) + 127 * Sin(lp - mp) -
        115 * Sin(lp + mp);
  const double lon = lp + sl / 1e6, lat = sb / 1e6, dist = 385000.56 + sr / 1000;
  return EclipticToEquatorial(ToJ2000Longitude(lon, t), lat, dist);
}

// IAU/WGCCRE 2009 orientation of the Moon: rotates equatorial J2000
// vectors into the body-fixed frame. d: days from J2000 (TDB).
struct Rotation {
  double m[3][3];
  Vec3 Apply(const Vec3& v) const {
    return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
  }
};

Rotation MoonOrientation(double d) {
  const double t = d / 36525.0;
  const double e1 = 125.045 - 0.0529921 * d, e2 = 250.089 - 0.1059842 * d, e3 = 260.008 + 13.0120009 * d;
  const double e4 = 176.625 + 13.3407154 * d, e5 = 357.529 + 0.9856003 * d, e6 = 311.589 + 26.4057084 * d;
  const double e7 = 134.963 + 13.0649930 * d, e8 = 276.617 + 0.3287146 * d, e9 = 34.226 + 1.7484877 * d;
  const double e10 = 15.134 - 0.1589763 * d, e11 = 119.743 + 0.0036096 * d, e12 = 239.961 + 0.1643573 * d;
  const double e13 = 25.053 + 12.9590088 * d;
  const double a0 = 269.9949 + 0.0031 * t - 3.8787 * Sin(e1) - 0.1204 * Sin(e2) + 0.0700 * Sin(e3) -
                    0.0172 * Sin(e4) + 0.0072 * Sin(e6) - 0.0052 * Sin(e10) + 0.0043 * Sin(e13);
  const double d0 = 66.5392 + 0.0130 * t + 1.5419 * Cos(e1) + 0.0239 * Cos(e2) - 0.0278 * Cos(e3) +
                    0.0068 * Cos(e4) - 0.0029 * Cos(e6) + 0.0009 * Cos(e7) + 0.0008 * Cos(e10) - 0.0009 * Cos(e13);
  const double w = 38.3213 + 13.17635815 * d - 1.4e-12 * d * d + 3.5610 * Sin(e1) + 0.1208 * Sin(e2) -
                   0.0642 * Sin(e3) + 0.0158 * Sin(e4) + 0.0252 * Sin(e5) - 0.0066 * Sin(e6) - 0.0047 * Sin(e7) -
                   0.0046 * Sin(e8) + 0.0028 * Sin(e9) + 0.0052 * Sin(e10) + 0.0040 * Sin(e11) +
                   0.0019 * Sin(e12) - 0.0044 * Sin(e13);
  // body = Rz(W) Rx(90 - d0) Rz(90 + a0) * equatorial
  const double ca = Cos(90 + a0), sa = Sin(90 + a0), cd = Cos(90 - d0), sd = Sin(90 - d0);
  const double cw = Cos(w), sw = Sin(w);
  const double rz1[3][3] = {{ca, sa, 0}, {-sa, ca, 0}, {0, 0, 1}};
  const double rx[3][3] = {{1, 0, 0}, {0, cd, sd}, {0, -sd, cd}};
  const double rz2[3][3] = {{cw, sw, 0}, {-sw, cw, 0}, {0, 0, 1}};
  double tmp[3][3] = {}, out[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) tmp[i][j] += rx[i][k] * rz1[k][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) out[i][j] += rz2[i][k] * tmp[k][j];
  Rotation r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = out[i][j];
  return r;
}

double Norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

void LatLon(const Vec3& v, double* lat, double* lon) {
  *lat = std::asin(v[2] / Norm(v)) / kDeg;
  *lon = std::atan2(v[1], v[0]) / kDeg;
}

}  // namespace

MoonEphemeris ComputeMoonEphemeris(int64_t tai_ns) {
  static const int64_t kMin = ParseUtcIso8601("1950-01-01T00:00:00Z");
  static const int64_t kMax = ParseUtcIso8601("2101-01-01T00:00:00Z");
  SELENE_THROW_UNLESS(tai_ns >= kMin && tai_ns < kMax,
                      "ephemeris: {} is outside the supported range 1950-01-01 .. 2100-12-31 UTC",
                      FormatUtcIso8601(tai_ns));
  const double days = TtSecondsSinceJ2000(tai_ns) / kSecondsPerDay;
  const double t = days / 36525.0;
  const Vec3 moon = MoonGeocentric(t);
  // The Sun as seen from the Moon: where it was one light time ago.
  Vec3 sun = SunGeocentric(t);
  for (int k = 0; k < 2; ++k) {
    const Vec3 rel{sun[0] - moon[0], sun[1] - moon[1], sun[2] - moon[2]};
    const double tau_days = Norm(rel) / kLightKmS / kSecondsPerDay;
    sun = SunGeocentric((days - tau_days) / 36525.0);
  }
  const Rotation rot = MoonOrientation(days);
  MoonEphemeris e;
  e.sun_km = rot.Apply({sun[0] - moon[0], sun[1] - moon[1], sun[2] - moon[2]});
  e.earth_km = rot.Apply({-moon[0], -moon[1], -moon[2]});
  e.sun_distance_km = Norm(e.sun_km);
  e.earth_distance_km = Norm(e.earth_km);
  LatLon(e.sun_km, &e.subsolar_lat_deg, &e.subsolar_lon_deg);
  LatLon(e.earth_km, &e.subearth_lat_deg, &e.subearth_lon_deg);
  return e;
}

Vec3 SitePosition(double lat_deg, double lon_deg, double height_m) {
  const double r = kMoonRadiusKm + height_m * 1e-3;
  return {r * Cos(lat_deg) * Cos(lon_deg), r * Cos(lat_deg) * Sin(lon_deg), r * Sin(lat_deg)};
}

Vec3 SiteEnuDirection(const Vec3& target_km, double lat_deg, double lon_deg, double height_m) {
  const Horizontal h = SiteHorizontal(target_km, lat_deg, lon_deg, height_m);
  return {Sin(h.azimuth_deg) * Cos(h.elevation_deg), Cos(h.azimuth_deg) * Cos(h.elevation_deg), Sin(h.elevation_deg)};
}

double SunFractionNotEclipsed(const Vec3& site_km, const Vec3& sun_km, const Vec3& earth_km) {
  const Vec3 s{sun_km[0] - site_km[0], sun_km[1] - site_km[1], sun_km[2] - site_km[2]};
  const Vec3 e{earth_km[0] - site_km[0], earth_km[1] - site_km[1], earth_km[2] - site_km[2]};
  const double ds = Norm(s), de = Norm(e);
  const double rs = std::asin(std::min(1.0, kSunRadiusKm / ds)), re = std::asin(std::min(1.0, kEarthRadiusKm / de));
  const double c = std::clamp((s[0] * e[0] + s[1] * e[1] + s[2] * e[2]) / (ds * de), -1.0, 1.0);
  const double sep = std::acos(c);
  if (de > ds || sep >= rs + re) return 1.0;  // the Earth is behind the Sun or clear of it
  if (sep <= re - rs) return 0.0;             // total
  if (sep <= rs - re) return 1.0 - (re * re) / (rs * rs);  // annular (cannot happen from the Moon)
  // overlap of two circles of angular radii rs, re at separation sep (small-angle plane geometry)
  const double a1 = std::acos(std::clamp((sep * sep + rs * rs - re * re) / (2 * sep * rs), -1.0, 1.0));
  const double a2 = std::acos(std::clamp((sep * sep + re * re - rs * rs) / (2 * sep * re), -1.0, 1.0));
  const double overlap = rs * rs * a1 + re * re * a2 -
                         0.5 * std::sqrt(std::max(0.0, (-sep + rs + re) * (sep + rs - re) * (sep - rs + re) *
                                                           (sep + rs + re)));
  return std::clamp(1.0 - overlap / (std::numbers::pi * rs * rs), 0.0, 1.0);
}

Horizontal SiteHorizontal(const Vec3& target_km, double lat_deg, double lon_deg, double height_m) {
  SELENE_THROW_UNLESS(std::isfinite(lat_deg) && std::abs(lat_deg) <= 90, "site latitude {} is off the body: expected -90..90 deg",
                      lat_deg);
  SELENE_THROW_UNLESS(std::isfinite(lon_deg) && std::abs(lon_deg) <= 360,
                      "site longitude {} is out of range: expected -360..360 deg", lon_deg);
  SELENE_THROW_UNLESS(std::isfinite(height_m) && height_m >= -20000 && height_m <= 100000,
                      "site height {} m is off the body: expected -20 km .. 100 km about the 1737.4 km sphere",
                      height_m);
  const double r = kMoonRadiusKm + height_m * 1e-3;
  const Vec3 up{Cos(lat_deg) * Cos(lon_deg), Cos(lat_deg) * Sin(lon_deg), Sin(lat_deg)};
  const Vec3 east{-Sin(lon_deg), Cos(lon_deg), 0};
  const Vec3 north{-Sin(lat_deg) * Cos(lon_deg), -Sin(lat_deg) * Sin(lon_deg), Cos(lat_deg)};
  const Vec3 v{target_km[0] - r * up[0], target_km[1] - r * up[1], target_km[2] - r * up[2]};
  const double n = Norm(v);
  const auto dot = [&](const Vec3& a) { return (a[0] * v[0] + a[1] * v[1] + a[2] * v[2]) / n; };
  Horizontal h;
  h.distance_km = n;
  h.elevation_deg = std::asin(std::clamp(dot(up), -1.0, 1.0)) / kDeg;
  double az = std::atan2(dot(east), dot(north)) / kDeg;
  if (az < 0) az += 360;
  h.azimuth_deg = az;
  return h;
}

}  // namespace selene
