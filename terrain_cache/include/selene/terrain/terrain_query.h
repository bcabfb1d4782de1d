// Queries on a terrain cache: height, normal, slope, rays, line of sight and
// local windows for the physics. World frame: x east, y north, z up, metres.
//
// Every query answers "no data" (an empty optional, or kNoData) where the
// posts it needs are missing; it never makes up a height. One TerrainQuery
// per thread: it remembers the last tile of each level for speed.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "selene/terrain/height_grid.h"
#include "selene/terrain/tile_cache.h"

namespace selene::terrain {

enum class RayResult { kHit, kMiss, kNoData };

struct RayHit {
  RayResult result = RayResult::kMiss;
  double distance = 0.0;  // along the ray to the hit (kHit) or the first missing post (kNoData)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

enum class Visibility { kVisible, kBlocked, kNoData };

struct SightLine {
  Visibility visibility = Visibility::kVisible;
  Eigen::Vector3d blocked_at = Eigen::Vector3d::Zero();  // first terrain point on the line (kBlocked)
};

class TerrainQuery {
 public:
  explicit TerrainQuery(TileCache* cache);

  // Bilinear height on a level (0 = full resolution), reading the tile if
  // it is not resident.
  std::optional<double> Height(double x, double y, int level = 0);
  // The same on the finest level whose tile is already resident; never
  // reads the disk. Empty when no level holds the point.
  std::optional<double> HeightResident(double x, double y, int* level_used = nullptr);
  // Upward unit normal of the bilinear surface.
  std::optional<Eigen::Vector3d> Normal(double x, double y, int level = 0);
  // Slope angle from the horizontal, radians.
  std::optional<double> Slope(double x, double y, int level = 0);

  // First intersection of origin + t * direction (t in [0, max_distance])
  // with the surface raised by clearance_m. direction need not be
  // normalised. A ray that leaves the terrain's extent is a kMiss (nothing
  // is known to block it); one that meets a hole inside it is kNoData.
  RayHit Raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance,
                 int level = 0, double clearance_m = 0.0);
  // Whether the segment from a to b clears the terrain by clearance_m.
  SightLine LineOfSight(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int level = 0, double clearance_m = 0.0);

  // The level's posts covering [cx - half_x, cx + half_x] x [cy - half_y,
  // cy + half_y], aligned with the level's own posts; posts outside the
  // terrain are missing. The layout (row-major, x fastest, j north) is the
  // one a physics heightfield reads.
  HeightGrid Window(double cx, double cy, double half_x, double half_y, int level = 0);

  // One post of a level by index; false when outside or missing.
  bool Post(int level, int i, int j, float* z);

  TileCache& cache() { return *cache_; }

 private:
  struct Cell {
    const Tile* tile;
    int a, b;      // cell's lower-left post within the tile
    double u, v;   // position inside the cell, [0, 1]
    double sx, sy; // spacing
  };
  // The cell under (x, y) on a level; false when outside the level.
  bool Locate(double x, double y, int level, bool load, Cell* cell);
  // The tile holding cell (ci, cj) through the memo; null when not
  // resident and load is false.
  const Tile* TileOfCell(int level, int ci, int cj, bool load);
  // The tile holding post (i, j) (inside the level), read if needed.
  const Tile* TileOfPost(int level, int i, int j);

  // A few recently used tiles per level, direct-mapped by tile position,
  // so queries that hop between neighbouring tiles skip the cache lookup.
  static constexpr int kMemo = 8;
  using Memo = std::array<std::shared_ptr<const Tile>, kMemo>;
  static int Slot(int tx, int ty) { return (tx + 3 * ty) & (kMemo - 1); }

  TileCache* cache_;
  std::vector<Memo> last_;    // per level
  std::vector<double> ray_ts_;  // scratch for Raycast, reused
};

}  // namespace selene::terrain
