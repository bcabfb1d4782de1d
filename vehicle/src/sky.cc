#include "selene/vehicle/sky.h"

#include <cmath>

#include <Eigen/Core>

#include "selene/runtime/ephemeris.h"
#include "selene/vehicle/sight.h"

namespace selene::vehicle {

void StepSky(const SkyParams& p, const SkyInput& in, SkyState* s) {
  const MoonEphemeris e = ComputeMoonEphemeris(in.tai_ns);
  // the sky where the rover is: over a long traverse near a pole the Sun's
  // elevation changes by degrees between the ends (85 S .. 90 S)
  double lat = p.site_lat_deg, lon = p.site_lon_deg, convergence = 0;
  if (in.geo) {
    const auto ll = in.geo->ToGeographic(in.x, in.y);
    const double g = in.geo->ConvergenceRad(in.x, in.y);
    if (std::isfinite(ll[0]) && std::isfinite(ll[1]) && std::isfinite(g)) {
      lat = ll[0];
      lon = ll[1];
      convergence = g;
    }
  }
  s->sun_enu = SiteEnuDirection(e.sun_km, lat, lon, p.site_height_m);
  s->earth_enu = SiteEnuDirection(e.earth_km, lat, lon, p.site_height_m);
  s->sun_distance_km = e.sun_distance_km;
  const Vec3 site = SitePosition(lat, lon, p.site_height_m);
  const double unclipped = SunFractionNotEclipsed(site, e.sun_km, e.earth_km);
  const Eigen::Vector3d at(in.x, in.y, in.z + p.antenna_height_m);
  // east/north/up into the terrain frame (grid convergence, dem.h)
  const double cg = std::cos(convergence), sg = std::sin(convergence);
  const auto clear = [&](const std::array<double, 3>& enu) {
    if (enu[2] <= 0) return false;
    const std::array<double, 3> dir{enu[0] * cg + enu[1] * sg, -enu[0] * sg + enu[1] * cg, enu[2]};
    return in.terrain ? AboveTerrainHorizon(in.terrain, at, dir, p.horizon_range_m, p.body_radius_m) : true;
  };
  s->sun_visible = clear(s->sun_enu) ? unclipped : 0.0;
  s->earth_visible = clear(s->earth_enu);
  ++s->samples;
  s->sun_visible_samples += s->sun_visible > 0;
  s->earth_visible_samples += s->earth_visible;
}

}  // namespace selene::vehicle
