#include "selene/vehicle/traverse.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "selene/runtime/check.h"

namespace selene::vehicle {

std::vector<Waypoint> LoadWaypoints(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: waypoint file not found", csv.string());
  std::vector<Waypoint> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    if (out.empty() && std::isalpha(static_cast<unsigned char>(line[b]))) continue;  // header
    std::vector<double> v;
    std::stringstream s(line);
    std::string field;
    for (int k = 0; std::getline(s, field, ','); ++k) {
      try {
        size_t used = 0;
        const double x = std::stod(field, &used);
        SELENE_THROW_UNLESS(field.find_first_not_of(" \t\r", used) == std::string::npos && std::isfinite(x), "x");
        v.push_back(x);
      } catch (const std::exception&) {
        throw Error(fmt::format("{}:{}: field {} '{}' is not a number (expected x_m,y_m[,dwell_s])", csv.string(), n,
                                k + 1, field));
      }
    }
    SELENE_THROW_UNLESS(v.size() == 2 || v.size() == 3, "{}:{}: expected x_m,y_m[,dwell_s], got {} fields",
                        csv.string(), n, v.size());
    SELENE_THROW_UNLESS(v.size() < 3 || v[2] >= 0, "{}:{}: dwell_s {} must be >= 0", csv.string(), n, v[2]);
    out.push_back({v[0], v[1], v.size() == 3 ? v[2] : 0.0});
  }
  SELENE_THROW_UNLESS(!out.empty(), "{}: no waypoints", csv.string());
  return out;
}

void ValidateTraverseParams(const TraverseParams& p) {
  SELENE_THROW_UNLESS(p.speed_m_s > 0 && p.speed_m_s <= 20, "traverse speed_m_s {} must lie in (0, 20]", p.speed_m_s);
  SELENE_THROW_UNLESS(p.capture_radius_m > 0 && p.capture_radius_m <= 1000,
                      "traverse capture_radius_m {} must lie in (0, 1000]", p.capture_radius_m);
}

namespace {
double GroundZ(terrain::TerrainQuery* t, double x, double y, double fallback, bool* known) {
  if (t == nullptr) {
    *known = true;
    return 0.0;
  }
  const auto h = t->Height(x, y);
  *known = h.has_value();
  return h.value_or(fallback);
}
}  // namespace

TraverseState InitialTraverseState(const TraverseParams& p, terrain::TerrainQuery* terrain) {
  TraverseState s;
  s.x = p.start_x;
  s.y = p.start_y;
  bool known = false;
  s.z = GroundZ(terrain, s.x, s.y, 0.0, &known);
  SELENE_THROW_UNLESS(known, "traverse start ({}, {}) is outside the terrain or over a hole", s.x, s.y);
  s.done = p.waypoints.empty();
  return s;
}

void StepTraverse(const TraverseParams& p, double dt, terrain::TerrainQuery* terrain, TraverseState* s,
                  TraverseOutput* out) {
  *out = {};
  if (s->done) return;
  if (s->dwell_left_s > 0) {
    s->dwell_left_s -= dt;
    if (s->dwell_left_s <= 0 && ++s->next >= p.waypoints.size()) s->done = true;
    return;
  }
  const Waypoint& w = p.waypoints[s->next];
  const double dx = w.x - s->x, dy = w.y - s->y, dist = std::hypot(dx, dy);
  // drive at the set speed, not beyond the point
  const double step = std::min(p.speed_m_s * dt, dist);
  if (dist > 0) {
    const double nx = s->x + dx / dist * step, ny = s->y + dy / dist * step;
    bool known = false;
    const double nz = GroundZ(terrain, nx, ny, s->z, &known);
    if (!known) ++s->no_data_steps;
    out->horizontal_speed_m_s = step / dt;
    out->vertical_speed_m_s = (nz - s->z) / dt;
    s->distance_m += std::hypot(step, nz - s->z);
    s->x = nx;
    s->y = ny;
    s->z = nz;
  }
  if (std::hypot(w.x - s->x, w.y - s->y) <= p.capture_radius_m) {
    ++s->reached;
    s->dwell_left_s = w.dwell_s;
    if (w.dwell_s <= 0 && ++s->next >= p.waypoints.size()) s->done = true;
  }
}

}  // namespace selene::vehicle
