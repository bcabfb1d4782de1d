// The Sun and the Earth over the rover (LSOS, seed 000 section IV.C: the
// power and communication analyses both need them): their directions in the
// local east/north/up frame where the rover stands, the Sun's distance, the
// fraction of the Sun that lights the panel (above the terrain horizon and
// not eclipsed by the Earth) and whether the Earth is above the terrain
// horizon. Over a long traverse near a pole the Sun's elevation changes by
// degrees between its ends, so the sky is computed at the rover when the
// terrain has a projected frame (FrameGeography), at the site otherwise.
// Frames: the terrain's (x east, y north, z up, metres) for the rover; the
// directions are ENU at the rover (or the site) and turn into the terrain
// frame by the grid convergence (dem.h) for the horizon test.
#pragma once

#include <array>
#include <cstdint>

#include "selene/terrain/dem.h"
#include "selene/terrain/terrain_query.h"

namespace selene::vehicle {

struct SkyParams {
  double site_lat_deg = 0, site_lon_deg = 0, site_height_m = 0;  // the sky without a projected frame
  double body_radius_m = 1737400;  // the horizon's curvature (sight.h; 0: flat)
  double antenna_height_m = 2;     // the horizon is seen from this high above the ground point
  double horizon_range_m = 50'000;  // terrain beyond it blocks nothing
};

struct SkyInput {
  int64_t tai_ns = 0;
  double x = 0, y = 0, z = 0;  // the rover's ground point, terrain frame
  // the terrain frame's geography (null: the sky at the site) and the
  // terrain whose horizon hides the Sun or the Earth (null: none)
  const terrain::FrameGeography* geo = nullptr;
  terrain::TerrainQuery* terrain = nullptr;
};

struct SkyState {
  // the latest sky (unit vectors, ENU)
  std::array<double, 3> sun_enu{0, 0, -1}, earth_enu{0, 0, -1};
  double sun_distance_km = 0;
  double sun_visible = 0;  // fraction of the disc lighting the rover: 0..1
  bool earth_visible = false;
  // how many skies were computed, and in how many the Sun (any of it) and
  // the Earth were visible
  int64_t samples = 0, sun_visible_samples = 0, earth_visible_samples = 0;
};

// Computes the sky for in.tai_ns and counts it. Never throws; reads tiles
// of the terrain (the cache may load them).
void StepSky(const SkyParams& p, const SkyInput& in, SkyState* s);

}  // namespace selene::vehicle
