#include "selene/terrain/terrain_query.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::terrain {

TerrainQuery::TerrainQuery(TileCache* cache) : cache_(cache) {
  SELENE_DEMAND(cache != nullptr);
  last_.resize(cache->index().levels.size());
}

bool TerrainQuery::Locate(double x, double y, int level, bool load, Cell* cell) {
  if (level < 0 || level >= static_cast<int>(last_.size())) return false;
  const CacheLevel& l = cache_->index().levels[level];
  const GridGeometry& g = l.geometry;
  const double fi = g.I(x), fj = g.J(y);
  if (!(fi >= 0 && fj >= 0 && fi <= g.width - 1 && fj <= g.height - 1)) return false;
  const int ts = cache_->index().tile_size;
  // cell index, clamped so the far edge belongs to the last cell
  const int ci = std::min(static_cast<int>(fi), std::max(0, g.width - 2));
  const int cj = std::min(static_cast<int>(fj), std::max(0, g.height - 2));
  const int tx = ci / ts, ty = cj / ts;
  std::shared_ptr<const Tile>& slot = last_[level][Slot(tx, ty)];
  const Tile* t = slot.get();
  if (t == nullptr || t->tx != tx || t->ty != ty) {
    if (!load && !cache_->Resident(level, tx, ty)) return false;
    slot = cache_->Get(level, tx, ty);
    t = slot.get();
    if (t == nullptr) return false;
  }
  *cell = {t, ci - t->i0, cj - t->j0, fi - ci, fj - cj, g.spacing_x, g.spacing_y};
  return true;
}

namespace {

// The four posts of a cell, or false if any is missing.
bool Corners(const Tile& t, int a, int b, double z[4]) {
  const int n = t.posts;
  const size_t k00 = static_cast<size_t>(b) * n + a;
  const size_t k[4] = {k00, k00 + 1, k00 + n, k00 + n + 1};
  for (int c = 0; c < 4; ++c) {
    if (!(t.flags[k[c]] & kValid)) return false;
    z[c] = t.z[k[c]];
  }
  return true;
}

double Bilinear(const double z[4], double u, double v) {
  return (1 - v) * ((1 - u) * z[0] + u * z[1]) + v * ((1 - u) * z[2] + u * z[3]);
}

}  // namespace

std::optional<double> TerrainQuery::Height(double x, double y, int level) {
  Cell c;
  double z[4];
  if (!Locate(x, y, level, true, &c) || !Corners(*c.tile, c.a, c.b, z)) return std::nullopt;
  return Bilinear(z, c.u, c.v);
}

std::optional<double> TerrainQuery::HeightResident(double x, double y, int* level_used) {
  for (int level = 0; level < static_cast<int>(last_.size()); ++level) {
    Cell c;
    double z[4];
    if (!Locate(x, y, level, false, &c)) continue;
    if (!Corners(*c.tile, c.a, c.b, z)) return std::nullopt;  // a hole is a hole on every level
    if (level_used) *level_used = level;
    return Bilinear(z, c.u, c.v);
  }
  return std::nullopt;
}

std::optional<Eigen::Vector3d> TerrainQuery::Normal(double x, double y, int level) {
  Cell c;
  double z[4];
  if (!Locate(x, y, level, true, &c) || !Corners(*c.tile, c.a, c.b, z)) return std::nullopt;
  // gradient of the bilinear patch at (u, v)
  const double dzdx = ((1 - c.v) * (z[1] - z[0]) + c.v * (z[3] - z[2])) / c.sx;
  const double dzdy = ((1 - c.u) * (z[2] - z[0]) + c.u * (z[3] - z[1])) / c.sy;
  return Eigen::Vector3d(-dzdx, -dzdy, 1.0).normalized();
}

std::optional<double> TerrainQuery::Slope(double x, double y, int level) {
  const auto n = Normal(x, y, level);
  if (!n) return std::nullopt;
  return std::acos(std::clamp(n->z(), -1.0, 1.0));
}

RayHit TerrainQuery::Raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance,
                             int level) {
  RayHit hit;
  const double len = direction.norm();
  if (len <= 0 || level < 0 || level >= static_cast<int>(last_.size())) return hit;
  const Eigen::Vector3d d = direction / len;
  const GridGeometry& g = cache_->index().levels[level].geometry;
  // March at half a post so no cell is skipped, then bisect the crossing.
  const double step = 0.5 * std::min(g.spacing_x, g.spacing_y);
  const auto above = [&](double t, bool* known) {
    const Eigen::Vector3d p = origin + t * d;
    const auto h = Height(p.x(), p.y(), level);
    *known = h.has_value();
    return h ? p.z() - *h : 0.0;
  };
  bool known = false;
  double t_prev = 0.0;
  double f_prev = above(0.0, &known);
  if (!known) return {RayResult::kNoData, 0.0, origin};
  if (f_prev <= 0) return {RayResult::kHit, 0.0, origin};
  for (double t = std::min(step, max_distance); t_prev < max_distance; t = std::min(t + step, max_distance)) {
    const double f = above(t, &known);
    if (!known) return {RayResult::kNoData, t, origin + t * d};
    if (f <= 0) {
      double lo = t_prev, hi = t;
      for (int k = 0; k < 40; ++k) {
        const double mid = 0.5 * (lo + hi);
        bool mk = false;
        (above(mid, &mk) > 0 ? lo : hi) = mid;
      }
      return {RayResult::kHit, hi, origin + hi * d};
    }
    t_prev = t;
    f_prev = f;
    if (t >= max_distance) break;
  }
  (void)f_prev;
  hit.result = RayResult::kMiss;
  hit.distance = max_distance;
  hit.point = origin + max_distance * d;
  return hit;
}

SightLine TerrainQuery::LineOfSight(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int level) {
  const Eigen::Vector3d ab = b - a;
  const double dist = ab.norm();
  SightLine s;
  if (dist <= 0) return s;
  // Stop just short of b: an endpoint standing on the ground is not blocked by it.
  const RayHit h = Raycast(a, ab, std::max(0.0, dist - 1e-6 * std::max(1.0, dist)), level);
  if (h.result == RayResult::kHit) {
    s.visibility = Visibility::kBlocked;
    s.blocked_at = h.point;
  } else if (h.result == RayResult::kNoData) {
    s.visibility = Visibility::kNoData;
  }
  return s;
}

bool TerrainQuery::Post(int level, int i, int j, float* z) {
  if (level < 0 || level >= static_cast<int>(last_.size())) return false;
  const GridGeometry& g = cache_->index().levels[level].geometry;
  if (i < 0 || j < 0 || i >= g.width || j >= g.height) return false;
  const int ts = cache_->index().tile_size;
  const int tx = std::min(i, std::max(0, g.width - 2)) / ts, ty = std::min(j, std::max(0, g.height - 2)) / ts;
  std::shared_ptr<const Tile>& slot = last_[level][Slot(tx, ty)];
  if (slot == nullptr || slot->tx != tx || slot->ty != ty) slot = cache_->Get(level, tx, ty);
  const size_t k = static_cast<size_t>(j - slot->j0) * slot->posts + (i - slot->i0);
  if (!(slot->flags[k] & kValid)) return false;
  *z = slot->z[k];
  return true;
}

HeightGrid TerrainQuery::Window(double cx, double cy, double half_x, double half_y, int level) {
  SELENE_THROW_UNLESS(level >= 0 && level < static_cast<int>(last_.size()), "terrain level {} does not exist",
                      level);
  SELENE_THROW_UNLESS(half_x > 0 && half_y > 0, "window half sizes must be positive");
  const GridGeometry& g = cache_->index().levels[level].geometry;
  const int ts = cache_->index().tile_size;
  const int i0 = static_cast<int>(std::floor(g.I(cx - half_x))), i1 = static_cast<int>(std::ceil(g.I(cx + half_x)));
  const int j0 = static_cast<int>(std::floor(g.J(cy - half_y))), j1 = static_cast<int>(std::ceil(g.J(cy + half_y)));
  GridGeometry w = g;
  w.width = i1 - i0 + 1;
  w.height = j1 - j0 + 1;
  w.origin_x = g.X(i0);
  w.origin_y = g.Y(j0);
  HeightGrid out(w);
  const int cells_x = std::max(1, g.width - 1), cells_y = std::max(1, g.height - 1);
  for (int j = j0; j <= j1; ++j) {
    if (j < 0 || j >= g.height) continue;
    for (int i = i0; i <= i1; ++i) {
      if (i < 0 || i >= g.width) continue;
      const int tx = std::min(i, cells_x - 1) / ts, ty = std::min(j, cells_y - 1) / ts;
      std::shared_ptr<const Tile>& slot = last_[level][Slot(tx, ty)];
      if (slot == nullptr || slot->tx != tx || slot->ty != ty) slot = cache_->Get(level, tx, ty);
      const Tile* t = slot.get();
      const size_t k = static_cast<size_t>(j - t->j0) * t->posts + (i - t->i0);
      if (t->flags[k] & kValid) out.Set(i - i0, j - j0, t->z[k], t->flags[k]);
    }
  }
  return out;
}

}  // namespace selene::terrain
