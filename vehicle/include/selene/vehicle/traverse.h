// A kinematic traverse for mission planning (LSOS-style batch runs): a
// point rover drives straight legs between navigation points at a set
// speed, on the terrain's surface, capturing each point within a radius and
// dwelling there for its science stop. It is the rover of `selene run`
// until the multibody vehicle lands; its speeds feed the power consumer.
// World frame: the terrain's (x east, y north, z up), metres.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "selene/terrain/terrain_query.h"

namespace selene::vehicle {

struct Waypoint {
  double x = 0, y = 0;
  double dwell_s = 0;  // science stop once reached
};

// Reads "x_m,y_m[,dwell_s]" lines (a header line and '#' comments are
// skipped). Throws selene::Error naming the file, the line and the field.
std::vector<Waypoint> LoadWaypoints(const std::filesystem::path& csv);

struct TraverseParams {
  std::vector<Waypoint> waypoints;
  double speed_m_s = 1.0;
  double capture_radius_m = 3.0;
  double start_x = 0, start_y = 0;
};

struct TraverseState {
  double x = 0, y = 0, z = 0;
  size_t next = 0;          // index of the point being driven to
  double dwell_left_s = 0;  // > 0 while stopped at a point
  double distance_m = 0;    // along the ground (3-D)
  int reached = 0;
  int no_data_steps = 0;    // steps over DEM holes (height held)
  bool done = false;
};

struct TraverseOutput {
  double horizontal_speed_m_s = 0, vertical_speed_m_s = 0;
};

void ValidateTraverseParams(const TraverseParams& p);  // throws selene::Error
// terrain may be null: flat ground at z = 0.
TraverseState InitialTraverseState(const TraverseParams& p, terrain::TerrainQuery* terrain);
void StepTraverse(const TraverseParams& p, double dt_s, terrain::TerrainQuery* terrain, TraverseState* s,
                  TraverseOutput* out);

}  // namespace selene::vehicle
