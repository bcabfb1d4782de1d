#include "selene/vehicle/route_planner.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <queue>
#include <sstream>

#include "selene/runtime/check.h"
#include "selene/terrain/terrain_maps.h"

namespace selene::vehicle {

std::vector<ScienceStop> LoadStops(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: stops file not found", csv.string());
  std::vector<ScienceStop> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    if (out.empty() && std::isalpha(static_cast<unsigned char>(line[b]))) continue;  // header
    std::vector<std::string> f;
    std::stringstream s(line);
    for (std::string field; std::getline(s, field, ',');) f.push_back(field);
    SELENE_THROW_UNLESS(f.size() == 3 || f.size() == 4, "{}:{}: expected lat_deg,lon_deg,dwell_s[,name], got {} fields",
                        csv.string(), n, f.size());
    double v[3];
    for (int k = 0; k < 3; ++k) {
      try {
        size_t used = 0;
        v[k] = std::stod(f[k], &used);
        SELENE_THROW_UNLESS(f[k].find_first_not_of(" \t\r", used) == std::string::npos && std::isfinite(v[k]), "x");
      } catch (const std::exception&) {
        throw Error(fmt::format("{}:{}: field {} '{}' is not a number (expected lat_deg,lon_deg,dwell_s[,name])",
                                csv.string(), n, k + 1, f[k]));
      }
    }
    SELENE_THROW_UNLESS(std::abs(v[0]) <= 90, "{}:{}: lat_deg {} must lie in -90..90", csv.string(), n, v[0]);
    SELENE_THROW_UNLESS(std::abs(v[1]) <= 360, "{}:{}: lon_deg {} must lie in -360..360", csv.string(), n, v[1]);
    SELENE_THROW_UNLESS(v[2] >= 0, "{}:{}: dwell_s {} must be >= 0", csv.string(), n, v[2]);
    std::string name = f.size() == 4 ? f[3] : fmt::format("stop {}", out.size());
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t\r") + 1);
    out.push_back({v[0], v[1], v[2], name});
  }
  SELENE_THROW_UNLESS(out.size() >= 2, "{}: a route needs at least two stops (the start and one more), got {}",
                      csv.string(), out.size());
  return out;
}

namespace {

constexpr double kRad = 180.0 / std::numbers::pi;
constexpr int kPlanSlopeSide = 4096;  // slope from the finest level with at most this many posts a side
constexpr int kDefaultCells = 1024;
constexpr int kMaxShortcutCells = 40;  // navigation points at least this close, in cells

struct Grid {
  int nx = 0, ny = 0;
  double x0 = 0, y0 = 0, cell = 0;  // centre of cell (0, 0), cell size
  std::vector<float> slope;          // steepest post of the cell, deg; NaN: missing data
  bool Free(int i, int j, double limit) const {
    if (i < 0 || j < 0 || i >= nx || j >= ny) return false;
    const float s = slope[static_cast<size_t>(j) * nx + i];
    return std::isfinite(s) && s <= limit;
  }
  std::array<double, 2> Centre(int i, int j) const { return {x0 + i * cell, y0 + j * cell}; }
  int I(double x) const { return static_cast<int>(std::lround((x - x0) / cell)); }
  int J(double y) const { return static_cast<int>(std::lround((y - y0) / cell)); }
};

Grid SlopeGrid(terrain::TerrainQuery* q, const RoutePlanParams& p) {
  const terrain::CacheIndex& index = q->cache().index();
  const int level = terrain::LevelForSide(index, kPlanSlopeSide);
  const terrain::GridGeometry& g = index.levels.at(level).geometry;
  const terrain::HeightGrid grid = q->Window(g.X(0.5 * (g.width - 1)), g.Y(0.5 * (g.height - 1)), 0.5 * g.size_x(),
                                             0.5 * g.size_y(), level);
  const std::vector<float> post_slope = terrain::SlopeDegrees(grid);
  const terrain::GridGeometry& w = grid.geometry();
  const double spacing = std::max(w.spacing_x, w.spacing_y);
  const double want = p.cell_m > 0 ? p.cell_m : std::max(w.size_x(), w.size_y()) / kDefaultCells;
  const int block = std::max(1, static_cast<int>(std::lround(want / spacing)));
  Grid out;
  out.cell = block * spacing;
  out.nx = (w.width + block - 1) / block;
  out.ny = (w.height + block - 1) / block;
  out.x0 = w.origin_x + 0.5 * (block - 1) * w.spacing_x;
  out.y0 = w.origin_y + 0.5 * (block - 1) * w.spacing_y;
  out.slope.assign(static_cast<size_t>(out.nx) * out.ny, 0.0f);
  for (int j = 0; j < w.height; ++j) {
    for (int i = 0; i < w.width; ++i) {
      float& c = out.slope[static_cast<size_t>(j / block) * out.nx + i / block];
      const float s = post_slope[grid.Index(i, j)];
      // missing data anywhere in the cell blocks it (NaN stays NaN)
      if (!std::isfinite(s) || !std::isfinite(c)) {
        c = std::numeric_limits<float>::quiet_NaN();
      } else {
        c = std::max(c, s);
      }
    }
  }
  return out;
}

// The largest 8-connected region of free cells (1) and the rest (0): a stop
// on a free cell cut off from it (a crater floor inside steep walls) could
// reach no other stop.
std::vector<uint8_t> LargestFreeRegion(const Grid& g, double limit) {
  const int n = g.nx * g.ny;
  std::vector<int> label(n, -1);
  std::vector<int> stack;
  int best = -1, best_size = 0, next = 0;
  for (int c0 = 0; c0 < n; ++c0) {
    if (label[c0] >= 0 || !g.Free(c0 % g.nx, c0 / g.nx, limit)) continue;
    int size = 0;
    stack.assign(1, c0);
    label[c0] = next;
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      ++size;
      const int ci = c % g.nx, cj = c / g.nx;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!g.Free(ci + di, cj + dj, limit)) continue;
          // the same no-corner-cutting rule as the search
          if (di != 0 && dj != 0 && (!g.Free(ci + di, cj, limit) || !g.Free(ci, cj + dj, limit))) continue;
          const int m = (cj + dj) * g.nx + ci + di;
          if (label[m] < 0) {
            label[m] = next;
            stack.push_back(m);
          }
        }
    }
    if (size > best_size) best_size = size, best = next;
    ++next;
  }
  std::vector<uint8_t> out(n, 0);
  for (int c = 0; c < n; ++c) out[c] = label[c] == best && best >= 0;
  return out;
}

// The nearest cell of the region to (i, j) within r cells (ring by ring).
bool NearestFree(const Grid& g, const std::vector<uint8_t>& region, int* i, int* j, int r) {
  const auto in = [&](int a, int b) {
    return a >= 0 && b >= 0 && a < g.nx && b < g.ny && region[static_cast<size_t>(b) * g.nx + a];
  };
  if (in(*i, *j)) return true;
  for (int d = 1; d <= r; ++d) {
    double best = 1e18;
    int bi = 0, bj = 0;
    for (int dj = -d; dj <= d; ++dj)
      for (int di = -d; di <= d; ++di) {
        if (std::max(std::abs(di), std::abs(dj)) != d || !in(*i + di, *j + dj)) continue;
        const double e = std::hypot(di, dj);
        if (e < best) best = e, bi = *i + di, bj = *j + dj;
      }
    if (best < 1e18) {
      *i = bi;
      *j = bj;
      return true;
    }
  }
  return false;
}

// Whether the straight segment between two cell centres crosses free cells only.
bool StraightFree(const Grid& g, double limit, int i0, int j0, int i1, int j1) {
  const int n = 4 * std::max(std::abs(i1 - i0), std::abs(j1 - j0));
  for (int k = 0; k <= n; ++k) {
    const double t = n ? static_cast<double>(k) / n : 0.0;
    if (!g.Free(static_cast<int>(std::lround(i0 + t * (i1 - i0))), static_cast<int>(std::lround(j0 + t * (j1 - j0))),
                limit))
      return false;
  }
  return true;
}

// A* from a to b over free cells, 8-connected; the cells of the path, a first.
std::vector<int> AStar(const Grid& g, const RoutePlanParams& p, int a, int b, std::vector<float>* cost,
                       std::vector<int>* parent, std::vector<uint8_t>* closed) {
  const int n = g.nx * g.ny;
  cost->assign(n, std::numeric_limits<float>::infinity());
  parent->assign(n, -1);
  closed->assign(n, 0);
  const auto factor = [&](int c) {
    const double s = g.slope[c] / p.max_slope_deg;
    return 1.0 + p.slope_weight * s * s;
  };
  const int bi = b % g.nx, bj = b / g.nx;
  const auto h = [&](int c) {  // octile distance: admissible, every step costs at least its length
    const double dx = std::abs(c % g.nx - bi), dy = std::abs(c / g.nx - bj);
    return g.cell * (std::max(dx, dy) + (std::numbers::sqrt2 - 1) * std::min(dx, dy));
  };
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  (*cost)[a] = 0;
  open.push({h(a), a});
  while (!open.empty()) {
    const int c = open.top().second;
    open.pop();
    if ((*closed)[c]) continue;
    (*closed)[c] = 1;
    if (c == b) break;
    const int ci = c % g.nx, cj = c / g.nx;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if ((di == 0 && dj == 0) || !g.Free(ci + di, cj + dj, p.max_slope_deg)) continue;
        // no corner cutting between two blocked cells
        if (di != 0 && dj != 0 && (!g.Free(ci + di, cj, p.max_slope_deg) || !g.Free(ci, cj + dj, p.max_slope_deg)))
          continue;
        const int m = (cj + dj) * g.nx + ci + di;
        if ((*closed)[m]) continue;
        const double step = g.cell * ((di && dj) ? std::numbers::sqrt2 : 1.0) * 0.5 * (factor(c) + factor(m));
        const double c2 = (*cost)[c] + step;
        if (c2 < (*cost)[m]) {
          (*cost)[m] = static_cast<float>(c2);
          (*parent)[m] = c;
          open.push({c2 + h(m), m});
        }
      }
  }
  std::vector<int> path;
  if (!(*closed)[b]) return path;
  for (int c = b; c != -1; c = (*parent)[c]) path.push_back(c);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace

PlannedRoute PlanRoute(terrain::TerrainQuery* q, const std::vector<std::array<double, 2>>& stops,
                       const std::vector<double>& dwell, const RoutePlanParams& p) {
  SELENE_THROW_UNLESS(stops.size() >= 2 && dwell.size() == stops.size(), "route: {} stops, {} dwell times",
                      stops.size(), dwell.size());
  SELENE_THROW_UNLESS(p.max_slope_deg > 0 && p.max_slope_deg <= 90 && p.slope_weight >= 0 && p.cell_m >= 0,
                      "route: max_slope_deg {} must lie in (0, 90], slope_weight {} and cell_m {} >= 0",
                      p.max_slope_deg, p.slope_weight, p.cell_m);
  const Grid g = SlopeGrid(q, p);
  PlannedRoute r;
  r.cell_m = g.cell;
  r.cells_x = g.nx;
  r.cells_y = g.ny;
  size_t blocked = 0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) blocked += !g.Free(i, j, p.max_slope_deg);
  r.blocked_fraction = static_cast<double>(blocked) / static_cast<double>(g.slope.size());
  // every stop on a cell of the largest free region
  const std::vector<uint8_t> region = LargestFreeRegion(g, p.max_slope_deg);
  constexpr int kSnapCells = 30;
  std::vector<int> cells;
  for (size_t k = 0; k < stops.size(); ++k) {
    int i = g.I(stops[k][0]), j = g.J(stops[k][1]);
    SELENE_THROW_UNLESS(i >= 0 && j >= 0 && i < g.nx && j < g.ny, "route: stop {} at ({:.0f}, {:.0f}) m is off the terrain",
                        k, stops[k][0], stops[k][1]);
    SELENE_THROW_UNLESS(NearestFree(g, region, &i, &j, kSnapCells),
                        "route: stop {} at ({:.0f}, {:.0f}) m has no cell within {} cells ({:.0f} m) under {} deg with "
                        "data that joins the largest traversable region",
                        k, stops[k][0], stops[k][1], kSnapCells, kSnapCells * g.cell, p.max_slope_deg);
    const auto c = g.Centre(i, j);
    r.stops_xy.push_back(c);
    r.snapped_m.push_back(std::hypot(c[0] - stops[k][0], c[1] - stops[k][1]));
    cells.push_back(j * g.nx + i);
  }
  std::vector<float> cost;
  std::vector<int> parent;
  std::vector<uint8_t> closed;
  std::array<double, 2> last = r.stops_xy[0];
  for (size_t k = 0; k + 1 < cells.size(); ++k) {
    const std::vector<int> path = AStar(g, p, cells[k], cells[k + 1], &cost, &parent, &closed);
    SELENE_THROW_UNLESS(!path.empty(), "route: no path from stop {} to stop {} under {} deg ({:.1f} % of the {} m "
                        "cells are blocked)",
                        k, k + 1, p.max_slope_deg, 100 * r.blocked_fraction, g.cell);
    for (const int c : path) r.max_cell_slope_deg = std::max<double>(r.max_cell_slope_deg, g.slope[c]);
    // string pulling: from each kept cell, the farthest cell of the path in
    // a straight free line (and at most kMaxShortcutCells ahead)
    size_t at = 0;
    while (at + 1 < path.size()) {
      size_t next = at + 1;
      for (size_t t = std::min(path.size() - 1, at + kMaxShortcutCells); t > at + 1; --t) {
        if (StraightFree(g, p.max_slope_deg, path[at] % g.nx, path[at] / g.nx, path[t] % g.nx, path[t] / g.nx)) {
          next = t;
          break;
        }
      }
      const auto c = g.Centre(path[next] % g.nx, path[next] / g.nx);
      const bool stop = next + 1 == path.size();
      r.points.push_back({c[0], c[1], stop ? dwell[k + 1] : 0.0});
      r.length_m += std::hypot(c[0] - last[0], c[1] - last[1]);
      last = c;
      at = next;
    }
    if (path.size() == 1) r.points.push_back({last[0], last[1], dwell[k + 1]});  // two stops on one cell
    r.stop_points.push_back(r.points.size() - 1);
  }
  return r;
}

}  // namespace selene::vehicle
