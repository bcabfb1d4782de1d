#include "selene/terrain/terrain_query.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::terrain {

TerrainQuery::TerrainQuery(TileCache* cache) : cache_(cache) {
  SELENE_DEMAND(cache != nullptr);
  last_.resize(cache->index().levels.size());
}

const Tile* TerrainQuery::TileOfCell(int level, int ci, int cj, bool load) {
  const int ts = cache_->index().tile_size;
  const int tx = ci / ts, ty = cj / ts;
  std::shared_ptr<const Tile>& slot = last_[level][Slot(tx, ty)];
  if (slot == nullptr || slot->tx != tx || slot->ty != ty) {
    if (!load && !cache_->Resident(level, tx, ty)) return nullptr;
    slot = cache_->Get(level, tx, ty);
  }
  return slot.get();
}

const Tile* TerrainQuery::TileOfPost(int level, int i, int j) {
  // a post on the far edge belongs to the last cell's tile
  const GridGeometry& g = cache_->index().levels[level].geometry;
  return TileOfCell(level, std::min(i, std::max(0, g.width - 2)), std::min(j, std::max(0, g.height - 2)), true);
}

bool TerrainQuery::Locate(double x, double y, int level, bool load, Cell* cell) {
  if (level < 0 || level >= static_cast<int>(last_.size())) return false;
  const CacheLevel& l = cache_->index().levels[level];
  const GridGeometry& g = l.geometry;
  const double fi = g.I(x), fj = g.J(y);
  if (!(fi >= 0 && fj >= 0 && fi <= g.width - 1 && fj <= g.height - 1)) return false;
  // cell index, clamped so the far edge belongs to the last cell
  const int ci = std::min(static_cast<int>(fi), std::max(0, g.width - 2));
  const int cj = std::min(static_cast<int>(fj), std::max(0, g.height - 2));
  const Tile* t = TileOfCell(level, ci, cj, load);
  if (t == nullptr) return false;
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
                             int level, double clearance_m) {
  const double len = direction.norm();
  if (len <= 0 || max_distance < 0 || level < 0 || level >= static_cast<int>(last_.size())) return {};
  const Eigen::Vector3d d = direction / len;
  const GridGeometry& g = cache_->index().levels[level].geometry;
  const auto inside = [&](const Eigen::Vector3d& p) {
    const double fi = g.I(p.x()), fj = g.J(p.y());
    return fi >= 0 && fj >= 0 && fi <= g.width - 1 && fj <= g.height - 1;
  };
  // f(t): height of the ray above the (raised) surface; empty over a hole.
  const auto f = [&](double t) -> std::optional<double> {
    const Eigen::Vector3d p = origin + t * d;
    const auto h = Height(p.x(), p.y(), level);
    if (!h) return std::nullopt;
    return p.z() - *h - clearance_m;
  };
  if (!inside(origin)) return {RayResult::kMiss, 0.0, origin};
  // Clip the ray where its track leaves the level's extent (slab test), so
  // a huge or infinite max_distance costs nothing and overflows nothing.
  {
    double t_exit = max_distance;
    const auto slab = [&](double o, double dir, double lo, double hi) {
      if (std::abs(dir) < 1e-300) return;
      const double t = ((dir > 0 ? hi : lo) - o) / dir;
      t_exit = std::min(t_exit, std::max(0.0, t));
    };
    slab(origin.x(), d.x(), g.X(0), g.X(g.width - 1));
    slab(origin.y(), d.y(), g.Y(0), g.Y(g.height - 1));
    if (t_exit < max_distance) {
      // up to the edge, then a miss if nothing was hit on the way
      const RayHit inner = Raycast(origin, d, t_exit * (1 - 1e-12), level, clearance_m);
      if (inner.result != RayResult::kMiss) return inner;
      return {RayResult::kMiss, t_exit, origin + t_exit * d};
    }
  }

  // The ray's horizontal track crosses grid lines at known t; inside one
  // cell the bilinear surface along the ray is a quadratic in t, so its
  // samples at the crossings plus the quadratic's vertex bound it exactly:
  // a grazing line over a sharp crest is not missed.
  std::vector<double>& ts = ray_ts_;
  ts.clear();
  ts.push_back(0.0);
  const auto add_crossings = [&](double o, double dir, double origin_g, double spacing, int posts) {
    if (std::abs(dir) < 1e-15) return;
    const double fi0 = (o - origin_g) / spacing;
    const double fi1 = (o + max_distance * dir - origin_g) / spacing;
    const int lo = static_cast<int>(std::ceil(std::min(fi0, fi1))), hi = static_cast<int>(std::floor(std::max(fi0, fi1)));
    for (int i = std::max(lo, 0); i <= std::min(hi, posts - 1); ++i) {
      const double t = (origin_g + i * spacing - o) / dir;
      if (t > 0 && t < max_distance) ts.push_back(t);
    }
  };
  add_crossings(origin.x(), d.x(), g.origin_x, g.spacing_x, g.width);
  add_crossings(origin.y(), d.y(), g.origin_y, g.spacing_y, g.height);
  ts.push_back(max_distance);
  std::sort(ts.begin(), ts.end());

  const auto bisect = [&](double lo, double hi) {
    for (int k = 0; k < 50; ++k) {
      const double mid = 0.5 * (lo + hi);
      const auto fm = f(mid);
      (fm && *fm > 0 ? lo : hi) = mid;
    }
    return RayHit{RayResult::kHit, hi, origin + hi * d};
  };
  auto f_prev = f(0.0);
  if (!f_prev) return {RayResult::kNoData, 0.0, origin};
  if (*f_prev <= 0) return {RayResult::kHit, 0.0, origin};
  double t_prev = 0.0;
  for (size_t k = 1; k < ts.size(); ++k) {
    const double t1 = ts[k];
    if (t1 <= t_prev) continue;
    if (!inside(origin + t1 * d)) {
      // leaves the terrain inside this cell: check up to the edge, then miss
      double lo = t_prev, hi = t1;
      for (int it = 0; it < 50; ++it) {
        const double mid = 0.5 * (lo + hi);
        (inside(origin + mid * d) ? lo : hi) = mid;
      }
      const auto fe = f(lo);
      if (fe && *fe <= 0) return bisect(t_prev, lo);
      return {RayResult::kMiss, hi, origin + hi * d};
    }
    const double tm = 0.5 * (t_prev + t1);
    const auto fm = f(tm), f1 = f(t1);
    if (!fm || !f1) return {RayResult::kNoData, fm ? t1 : tm, origin + (fm ? t1 : tm) * d};
    // vertex of the quadratic through (t_prev, f_prev), (tm, fm), (t1, f1)
    const double h = 0.5 * (t1 - t_prev);
    const double c2 = (*f1 - 2 * *fm + *f_prev) / (2 * h * h);
    if (c2 > 0) {
      const double tv = tm - (*f1 - *f_prev) / (4 * h * c2);
      if (tv > t_prev && tv < t1) {
        const auto fv = f(tv);
        if (fv && *fv <= 0) return bisect(t_prev, tv);
      }
    }
    if (*fm <= 0) return bisect(t_prev, tm);
    if (*f1 <= 0) return bisect(tm, t1);
    t_prev = t1;
    f_prev = f1;
  }
  return {RayResult::kMiss, max_distance, origin + max_distance * d};
}

SightLine TerrainQuery::LineOfSight(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int level,
                                    double clearance_m) {
  const Eigen::Vector3d ab = b - a;
  const double dist = ab.norm();
  SightLine s;
  if (dist <= 0) return s;
  // Stop just short of b: an endpoint standing on the ground is not blocked by it.
  const RayHit h = Raycast(a, ab, std::max(0.0, dist - 1e-6 * std::max(1.0, dist)), level, clearance_m);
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
  const Tile* t = TileOfPost(level, i, j);
  const size_t k = static_cast<size_t>(j - t->j0) * t->posts + (i - t->i0);
  if (!(t->flags[k] & kValid)) return false;
  *z = t->z[k];
  return true;
}

HeightGrid TerrainQuery::Window(double cx, double cy, double half_x, double half_y, int level) {
  SELENE_THROW_UNLESS(level >= 0 && level < static_cast<int>(last_.size()), "terrain level {} does not exist",
                      level);
  SELENE_THROW_UNLESS(half_x > 0 && half_y > 0, "window half sizes must be positive");
  const GridGeometry& g = cache_->index().levels[level].geometry;
  const int i0 = static_cast<int>(std::floor(g.I(cx - half_x))), i1 = static_cast<int>(std::ceil(g.I(cx + half_x)));
  const int j0 = static_cast<int>(std::floor(g.J(cy - half_y))), j1 = static_cast<int>(std::ceil(g.J(cy + half_y)));
  GridGeometry w = g;
  w.width = i1 - i0 + 1;
  w.height = j1 - j0 + 1;
  w.origin_x = g.X(i0);
  w.origin_y = g.Y(j0);
  HeightGrid out(w);
  for (int j = j0; j <= j1; ++j) {
    if (j < 0 || j >= g.height) continue;
    for (int i = i0; i <= i1; ++i) {
      if (i < 0 || i >= g.width) continue;
      const Tile* t = TileOfPost(level, i, j);
      const size_t k = static_cast<size_t>(j - t->j0) * t->posts + (i - t->i0);
      if (t->flags[k] & kValid) out.Set(i - i0, j - j0, t->z[k], t->flags[k]);
    }
  }
  return out;
}

}  // namespace selene::terrain
