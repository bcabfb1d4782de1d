// Links between assets (LSOS's coordinated operations): each rover's path to
// the base, directly or relayed through other rovers and repeater masts
// when terrain blocks the direct line, with a free-space link budget per hop.
//
// A hop is up when its antennas see each other (AntennaLineOfSight, the
// terrain ray of sight.h) and its margin is >= 0 dB. The margin is the
// received power above the receiver's sensitivity, by the Friis transmission
// equation in decibels (H. T. Friis, "A note on a simple transmission
// formula", Proc. IRE 34, 1946):
//   P_r = P_t + G_t + G_r - L_fs - L_sys,   L_fs = 20 log10(4 pi d f / c)
// (dBm, dBi, dB; d the antennas' distance in metres, f the carrier in Hz,
// c = 299 792 458 m/s). Free space only: no ground reflection, no
// diffraction over a blocking ridge (a blocked hop is down).
// A path is the one with the fewest hops whose hops are all up, among
// those the widest (the largest margin of its worst hop).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "selene/terrain/terrain_query.h"

namespace selene::vehicle {

struct LinkBudgetParams {
  double frequency_hz = 2.4e9;       // an S-band / 802.11 surface network
  double tx_power_dbm = 30;          // 1 W
  double antenna_gain_dbi = 6;       // each end
  double system_loss_db = 3;         // cables, pointing, polarisation
  double rx_sensitivity_dbm = -95;   // the lowest power the receiver decodes
};

// Throws selene::Error naming the bad field.
void ValidateLinkBudgetParams(const LinkBudgetParams& p);

// 20 log10(4 pi d f / c), dB; d > 0.
double FreeSpacePathLossDb(double distance_m, double frequency_hz);
// The margin of a hop of distance_m: P_t + 2 G - L_fs - L_sys - sensitivity, dB.
double LinkMarginDb(const LinkBudgetParams& p, double distance_m);

struct LinkNode {
  Eigen::Vector3d antenna = Eigen::Vector3d::Zero();  // terrain frame
  bool relay = false;                                 // may carry others' links
};

// Each pair's hop: whether the antennas see each other and the margin.
struct LinkGraph {
  int n = 0;
  std::vector<uint8_t> visible;  // n x n, symmetric
  std::vector<double> margin_db;  // n x n
  bool up(int i, int j) const { return visible[i * n + j] && margin_db[i * n + j] >= 0; }
};

// The hops between every pair of nodes over the terrain (null: flat, all
// visible), with clearance_m and the body's curvature as AntennaLineOfSight.
LinkGraph BuildLinkGraph(const std::vector<LinkNode>& nodes, const LinkBudgetParams& budget,
                         terrain::TerrainQuery* terrain, double clearance_m, double body_radius_m);

// A node's path to node `base`: nodes from the source to the base (empty:
// no link), and its worst hop's margin. allowed_relay[k] false keeps node k
// out of the path (it relays only if nodes[k].relay too).
struct LinkPath {
  std::vector<int> nodes;  // source, relays..., base; empty: no link
  double margin_db = 0;
  bool linked() const { return !nodes.empty(); }
  int hops() const { return nodes.empty() ? 0 : static_cast<int>(nodes.size()) - 1; }
};
LinkPath BestLinkPath(const LinkGraph& g, const std::vector<LinkNode>& nodes, int source, int base,
                      const std::vector<bool>& allowed_relay);

}  // namespace selene::vehicle
