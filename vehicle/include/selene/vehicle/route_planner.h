// Route planning for long traverses (LSOS section V.B: "navigation points
// were used to define the path to a higher resolution than waypoints in order
// to avoid hazards"; the paper chose them by hand, avoiding missing terrain
// data and steep ground). Here A* on a coarse grid over the terrain's slope
// chooses them: a cell is blocked where any of its posts is steeper than the
// limit or has no data; a step costs its length times
// 1 + slope_weight * (slope / max_slope)^2 (the cell's steepest post).
// World frame: the terrain's (x east, y north, z up), metres.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "selene/terrain/terrain_query.h"
#include "selene/vehicle/traverse.h"

namespace selene::vehicle {

// A science stop: where the rover stops, for how long.
struct ScienceStop {
  double lat_deg = 0, lon_deg = 0;
  double dwell_s = 0;
  std::string name;
};

// Reads "lat_deg,lon_deg,dwell_s[,name]" lines (a header line and '#'
// comments are skipped). Throws selene::Error naming the file, the line and
// the field.
std::vector<ScienceStop> LoadStops(const std::filesystem::path& csv);

struct RoutePlanParams {
  double max_slope_deg = 20;
  double cell_m = 0;  // 0: about 1024 cells on the terrain's longer side
  double slope_weight = 1;
};

struct PlannedRoute {
  // navigation points from the first stop on, the first one excluded (it is
  // the start); each stop's point carries its dwell
  std::vector<Waypoint> points;
  std::vector<size_t> stop_points;             // index in points of stops 1..n-1
  std::vector<std::array<double, 2>> stops_xy;  // where each stop was planned to (cell centre)
  std::vector<double> snapped_m;               // how far each stop moved to reach a free cell
  double cell_m = 0;
  int cells_x = 0, cells_y = 0;
  double blocked_fraction = 0;     // of the grid's cells
  double length_m = 0;             // planar, along the navigation points
  double max_cell_slope_deg = 0;   // steepest cell the route crosses
};

// Plans stop 0 -> stop 1 -> ... through free cells. stops_xy are the stops
// in the terrain frame (see terrain::GeographicToFrame). Throws
// selene::Error naming the stop when a stop has no cell of the largest
// connected free region within 30 cells (it snaps to the nearest such cell,
// reported as snapped_m) or a leg has no path under the limit.
PlannedRoute PlanRoute(terrain::TerrainQuery* terrain, const std::vector<std::array<double, 2>>& stops_xy,
                       const std::vector<double>& dwell_s, const RoutePlanParams& params);

}  // namespace selene::vehicle
