#include "selene/vehicle/sight.h"

namespace selene::vehicle {

terrain::Visibility AntennaLineOfSight(terrain::TerrainQuery* terrain, const Eigen::Vector3d& rover_antenna,
                                       const Eigen::Vector3d& base_antenna, double clearance_m) {
  return terrain->LineOfSight(rover_antenna, base_antenna, 0, clearance_m).visibility;
}

bool AboveTerrainHorizon(terrain::TerrainQuery* terrain, const Eigen::Vector3d& point,
                         const std::array<double, 3>& dir_enu, double max_range_m) {
  if (dir_enu[2] <= 0) return false;
  const terrain::RayHit hit =
      terrain->Raycast(point, Eigen::Vector3d(dir_enu[0], dir_enu[1], dir_enu[2]), max_range_m, 0, 0.0);
  return hit.result == terrain::RayResult::kMiss;
}

}  // namespace selene::vehicle
