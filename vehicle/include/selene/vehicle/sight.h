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

// The body's curvature (body_radius_m > 0; 0: a flat world). A local map
// frame holds heights above the sphere over planar x, y, so it leaves out
// how the surface falls away below a tangent plane: at a horizontal
// distance d the ground lies d^2 / (2 R) lower (on the Moon 29 m at 10 km,
// 720 m at 50 km). A chord of horizontal length D between two points
// therefore has the sphere bulging above it by s (1 - s) D^2 / (2 R) at
// fraction s. Both queries below add that to the terrain they test against.

// Antenna to antenna; blocked when terrain comes within clearance_m of the
// line. kNoData where the line crosses a hole in the DEM.
terrain::Visibility AntennaLineOfSight(terrain::TerrainQuery* terrain, const Eigen::Vector3d& rover_antenna,
                                       const Eigen::Vector3d& base_antenna, double clearance_m,
                                       double body_radius_m = 0);

// Whether a distant body in direction dir_enu (unit, east/north/up) clears
// the terrain seen from point within max_range_m (beyond the DEM nothing
// is known to block it). False below the mathematical horizon too.
bool AboveTerrainHorizon(terrain::TerrainQuery* terrain, const Eigen::Vector3d& point,
                         const std::array<double, 3>& dir_enu, double max_range_m, double body_radius_m = 0);

}  // namespace selene::vehicle
