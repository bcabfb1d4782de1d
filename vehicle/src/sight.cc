#include "selene/vehicle/sight.h"

#include <algorithm>
#include <cmath>

namespace selene::vehicle {
namespace {

// The finest level whose post spacing is at least `step` (the coarsest if none).
int LevelForStep(terrain::TerrainQuery* t, double step) {
  const auto& levels = t->cache().index().levels;
  for (size_t l = 0; l < levels.size(); ++l)
    if (levels[l].geometry.spacing_x >= step) return static_cast<int>(l);
  return static_cast<int>(levels.size()) - 1;
}

constexpr int kMaxSamples = 2000;  // along one line of sight

}  // namespace

terrain::Visibility AntennaLineOfSight(terrain::TerrainQuery* terrain, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, double clearance_m, double body_radius_m) {
  if (body_radius_m <= 0) return terrain->LineOfSight(a, b, 0, clearance_m).visibility;
  // March the chord on the level fine enough for about kMaxSamples samples,
  // testing the terrain raised by the sphere's bulge above the chord.
  const double D = (b - a).head<2>().norm();
  const double spacing0 = terrain->cache().index().levels.front().geometry.spacing_x;
  if (D <= spacing0) return terrain::Visibility::kVisible;
  const int level = LevelForStep(terrain, D / kMaxSamples);
  const double step = terrain->cache().index().levels[level].geometry.spacing_x;
  const int n = static_cast<int>(std::ceil(D / step));
  const double bulge = D * D / (2 * body_radius_m);
  // the end posts stand on the ground: skip one post at each end
  for (int k = 1; k < n; ++k) {
    const double s = static_cast<double>(k) / n;
    const Eigen::Vector3d p = a + s * (b - a);
    const auto h = terrain->Height(p.x(), p.y(), level);
    if (!h) return terrain::Visibility::kNoData;
    if (*h + s * (1 - s) * bulge + clearance_m >= p.z()) return terrain::Visibility::kBlocked;
  }
  return terrain::Visibility::kVisible;
}

bool AboveTerrainHorizon(terrain::TerrainQuery* terrain, const Eigen::Vector3d& point,
                         const std::array<double, 3>& dir_enu, double max_range_m, double body_radius_m) {
  if (dir_enu[2] <= 0) return false;
  if (body_radius_m <= 0) {
    const terrain::RayHit hit =
        terrain->Raycast(point, Eigen::Vector3d(dir_enu[0], dir_enu[1], dir_enu[2]), max_range_m, 0, 0.0);
    return hit.result == terrain::RayResult::kMiss;
  }
  // March outward along the ground track, steps growing with the distance
  // (the terrain that can hide the Sun far away is large), on the level that
  // suits each step; ground falls away by d^2 / (2 R). Beyond the terrain
  // nothing is known to block the ray.
  const double horiz = std::hypot(dir_enu[0], dir_enu[1]);
  if (horiz < 1e-9) return true;
  const double ux = dir_enu[0] / horiz, uy = dir_enu[1] / horiz, rise = dir_enu[2] / horiz;
  const double spacing0 = terrain->cache().index().levels.front().geometry.spacing_x;
  for (double d = spacing0; d <= max_range_m;) {
    const double step = std::max(spacing0, d / 200);
    const int level = LevelForStep(terrain, 0.5 * step);
    const auto h = terrain->Height(point.x() + d * ux, point.y() + d * uy, level);
    if (!h) {
      // off the terrain: nothing more to test; a hole inside it: unknown,
      // not visible (as the flat ray's kNoData)
      const terrain::GridGeometry& g = terrain->cache().index().levels[level].geometry;
      const double x = point.x() + d * ux, y = point.y() + d * uy;
      return !(x >= g.X(0) && x <= g.X(g.width - 1) && y >= g.Y(0) && y <= g.Y(g.height - 1));
    }
    if (*h - d * d / (2 * body_radius_m) > point.z() + d * rise) return false;
    d += step;
  }
  return true;
}

}  // namespace selene::vehicle
