#include "selene/vehicle/relay_link.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/vehicle/sight.h"

namespace selene::vehicle {

void ValidateLinkBudgetParams(const LinkBudgetParams& p) {
  SELENE_THROW_UNLESS(std::isfinite(p.frequency_hz) && p.frequency_hz > 0, "link frequency {} Hz must be > 0",
                      p.frequency_hz);
  SELENE_THROW_UNLESS(std::isfinite(p.tx_power_dbm) && std::isfinite(p.antenna_gain_dbi) &&
                          std::isfinite(p.system_loss_db) && std::isfinite(p.rx_sensitivity_dbm),
                      "link budget: every figure must be finite");
  SELENE_THROW_UNLESS(p.system_loss_db >= 0, "link system loss {} dB must be >= 0", p.system_loss_db);
}

double FreeSpacePathLossDb(double distance_m, double frequency_hz) {
  constexpr double kC = 299792458.0;
  return 20 * std::log10(4 * std::numbers::pi * distance_m * frequency_hz / kC);
}

double LinkMarginDb(const LinkBudgetParams& p, double distance_m) {
  // below a wavelength the far-field formula means nothing: hold it there
  const double d = std::max(distance_m, 299792458.0 / p.frequency_hz);
  return p.tx_power_dbm + 2 * p.antenna_gain_dbi - FreeSpacePathLossDb(d, p.frequency_hz) - p.system_loss_db -
         p.rx_sensitivity_dbm;
}

LinkGraph BuildLinkGraph(const std::vector<LinkNode>& nodes, const LinkBudgetParams& budget,
                         terrain::TerrainQuery* terrain, double clearance_m, double body_radius_m) {
  LinkGraph g;
  g.n = static_cast<int>(nodes.size());
  g.visible.assign(static_cast<size_t>(g.n * g.n), 0);
  g.margin_db.assign(static_cast<size_t>(g.n * g.n), -std::numeric_limits<double>::infinity());
  for (int i = 0; i < g.n; ++i) {
    for (int j = i + 1; j < g.n; ++j) {
      const Eigen::Vector3d& a = nodes[i].antenna;
      const Eigen::Vector3d& b = nodes[j].antenna;
      const bool seen = !terrain || AntennaLineOfSight(terrain, a, b, clearance_m, body_radius_m) ==
                                        terrain::Visibility::kVisible;
      const double m = LinkMarginDb(budget, (a - b).norm());
      g.visible[i * g.n + j] = g.visible[j * g.n + i] = seen;
      g.margin_db[i * g.n + j] = g.margin_db[j * g.n + i] = m;
    }
  }
  return g;
}

LinkPath BestLinkPath(const LinkGraph& g, const std::vector<LinkNode>& nodes, int source, int base,
                      const std::vector<bool>& allowed_relay) {
  SELENE_DEMAND(source >= 0 && source < g.n && base >= 0 && base < g.n && source != base);
  // breadth first from the source, layer by layer: a node's fewest hops,
  // and among paths of that many the widest bottleneck
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  std::vector<int> hops(g.n, -1), prev(g.n, -1);
  std::vector<double> width(g.n, kNone);
  hops[source] = 0;
  width[source] = std::numeric_limits<double>::infinity();
  std::vector<int> layer{source};
  for (int k = 1; !layer.empty() && hops[base] < 0; ++k) {
    std::vector<int> next;
    for (int j = 0; j < g.n; ++j) {
      if (hops[j] >= 0) continue;
      double best = kNone;
      int from = -1;
      for (const int i : layer) {
        // only the source and relays pass a link on
        if (i != source && !(nodes[i].relay && allowed_relay[i])) continue;
        if (!g.up(i, j)) continue;
        const double w = std::min(width[i], g.margin_db[i * g.n + j]);
        if (w > best) best = w, from = i;
      }
      if (from >= 0) {
        hops[j] = k;
        prev[j] = from;
        width[j] = best;
        next.push_back(j);
      }
    }
    layer = std::move(next);
  }
  LinkPath p;
  if (hops[base] < 0) return p;
  for (int v = base; v >= 0; v = prev[v]) p.nodes.insert(p.nodes.begin(), v);
  p.margin_db = width[base];
  return p;
}

}  // namespace selene::vehicle
