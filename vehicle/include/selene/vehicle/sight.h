// Line of sight by terrain ray (LSOS section IV.A renders it; here a ray
// through the terrain cache does the same job): rover antenna to a base
// antenna, and the Sun or the Earth above the local terrain horizon.
// World frame: the terrain's, x east, y north, z up, metres; a local DEM
// frame is centred on its site, so its axes are the site's east, north, up.
#pragma once

#include <array>

#include <Eigen/Core>

#include "selene/terrain/terrain_query.h"

namespace selene::vehicle {

// Antenna to antenna; blocked when terrain comes within clearance_m of the
// line. kNoData where the line crosses a hole in the DEM.
terrain::Visibility AntennaLineOfSight(terrain::TerrainQuery* terrain, const Eigen::Vector3d& rover_antenna,
                                       const Eigen::Vector3d& base_antenna, double clearance_m);

// Whether a distant body in direction dir_enu (unit, east/north/up) clears
// the terrain seen from point within max_range_m (beyond the DEM nothing
// is known to block it). False below the mathematical horizon too.
bool AboveTerrainHorizon(terrain::TerrainQuery* terrain, const Eigen::Vector3d& point,
                         const std::array<double, 3>& dir_enu, double max_range_m);

}  // namespace selene::vehicle
