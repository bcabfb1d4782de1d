// Sun and Earth as seen from the Moon, from published analytic series; no
// SPICE kernels, no network.
//
//   Sun: J. Meeus, Astronomical Algorithms (2nd ed., 1998), ch. 25, the
//        low-accuracy solar theory (~0.01 deg), geometric, referred to the
//        J2000 ecliptic by Meeus's precession correction.
//   Moon: Meeus ch. 47, the ELP-2000/82 truncation (Tables 47.A and 47.B:
//        ~10" in longitude, ~4" in latitude), same reduction to J2000.
//   Lunar orientation: the IAU/WGCCRE 2009 rotation model of the Moon
//        (Archinal et al., Celest. Mech. Dyn. Astr. 109, 2011), pole right
//        ascension, declination and prime meridian with the E1..E13 terms.
//        It approximates the mean-Earth/polar-axis frame that lunar DEMs use.
//
// Frame of the results: Moon body-fixed (x towards 0 N 0 E, z the north
// pole), origin at the Moon's centre, km. Light time from the Sun to the
// Moon (~499 s) is applied; TDB is taken as TT (< 2 ms). Valid for UTC
// 1950-2100; outside, a selene::Error.
#pragma once

#include <array>
#include <cstdint>

namespace selene {

using Vec3 = std::array<double, 3>;

struct MoonEphemeris {
  Vec3 sun_km{};    // Sun from the Moon's centre, Moon body-fixed
  Vec3 earth_km{};  // Earth from the Moon's centre, Moon body-fixed
  double subsolar_lat_deg = 0, subsolar_lon_deg = 0;    // east-positive, (-180, 180]
  double subearth_lat_deg = 0, subearth_lon_deg = 0;
  double sun_distance_km = 0, earth_distance_km = 0;
};

// Throws selene::Error outside 1950-01-01 .. 2100-12-31 UTC.
MoonEphemeris ComputeMoonEphemeris(int64_t tai_ns);

struct Horizontal {
  double azimuth_deg = 0;    // from north through east, [0, 360)
  double elevation_deg = 0;  // above the local horizontal of the sphere
  double distance_km = 0;
};

inline constexpr double kMoonRadiusKm = 1737.4;  // IAU mean radius

// Direction of a body-fixed target from a site on the Moon at latitude,
// east longitude (deg) and height above the 1737.4 km sphere (m). Throws
// selene::Error for a latitude outside [-90, 90], a longitude outside
// [-360, 360] or a height outside [-20 km, 100 km].
Horizontal SiteHorizontal(const Vec3& target_km, double lat_deg, double lon_deg, double height_m);

// Unit vector to a body-fixed target from a site, in the site's east,
// north, up axes (the local frame of a DEM centred there).
Vec3 SiteEnuDirection(const Vec3& target_km, double lat_deg, double lon_deg, double height_m);

inline constexpr double kSunRadiusKm = 696000.0;     // IAU 2015 nominal
inline constexpr double kEarthRadiusKm = 6378.137;   // equatorial; the atmosphere is ignored

// Fraction of the solar disc not hidden by the Earth's disc, as seen from a
// site (body-fixed position, km): 1 in daylight, 0 in a total lunar
// eclipse. Discs are uniform (no limb darkening).
double SunFractionNotEclipsed(const Vec3& site_km, const Vec3& sun_km, const Vec3& earth_km);

// A site's body-fixed position, km.
Vec3 SitePosition(double lat_deg, double lon_deg, double height_m);

}  // namespace selene
