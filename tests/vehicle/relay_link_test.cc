#include "selene/vehicle/relay_link.h"

#include <cmath>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

TEST(RelayLink, FreeSpaceLossIsFriisInDecibels) {
  // 20 log10(4 pi d f / c): 1 km at 2.4 GHz is 100.05 dB, and every
  // doubling of distance or frequency adds 6.02 dB
  EXPECT_NEAR(FreeSpacePathLossDb(1000, 2.4e9), 100.05, 0.01);
  EXPECT_NEAR(FreeSpacePathLossDb(2000, 2.4e9) - FreeSpacePathLossDb(1000, 2.4e9), 6.02, 0.01);
  EXPECT_NEAR(FreeSpacePathLossDb(1000, 4.8e9) - FreeSpacePathLossDb(1000, 2.4e9), 6.02, 0.01);
  // the margin: 30 dBm + 2 x 6 dBi - 100.05 dB - 3 dB + 95 dBm
  LinkBudgetParams p;
  EXPECT_NEAR(LinkMarginDb(p, 1000), 30 + 12 - 100.05 - 3 + 95, 0.01);
  p.frequency_hz = 0;
  EXPECT_THROW(ValidateLinkBudgetParams(p), Error);
}

// Nodes on flat ground: base 0, then the rest; hops up or down by hand.
LinkGraph RelayTestGraph(int n, std::initializer_list<std::pair<int, int>> up, std::initializer_list<double> margins = {}) {
  LinkGraph g;
  g.n = n;
  g.visible.assign(n * n, 0);
  g.margin_db.assign(n * n, 40.0);
  for (const auto& [i, j] : up) g.visible[i * n + j] = g.visible[j * n + i] = 1;
  int k = 0;
  for (const auto& [i, j] : up) {
    if (k < static_cast<int>(margins.size())) g.margin_db[i * n + j] = g.margin_db[j * n + i] = margins.begin()[k];
    ++k;
  }
  return g;
}

TEST(RelayLink, DirectWhenItIsUpElseThroughARelay) {
  std::vector<LinkNode> nodes(4);
  nodes[1].relay = true;  // rover 1 relays, rover 2 and mast 3 (not a relay here) do not
  const std::vector<bool> all(4, true);
  // 2 sees the base: direct, one hop
  LinkPath p = BestLinkPath(RelayTestGraph(4, {{2, 0}, {2, 1}, {1, 0}}), nodes, 2, 0, all);
  EXPECT_EQ(p.nodes, (std::vector<int>{2, 0}));
  // the direct line blocked: through 1
  p = BestLinkPath(RelayTestGraph(4, {{2, 1}, {1, 0}}), nodes, 2, 0, all);
  EXPECT_EQ(p.nodes, (std::vector<int>{2, 1, 0}));
  EXPECT_EQ(p.hops(), 2);
  // 3 sees both but is no relay: no link
  p = BestLinkPath(RelayTestGraph(4, {{2, 3}, {3, 0}}), nodes, 2, 0, all);
  EXPECT_FALSE(p.linked());
  // a relay the source may not use (its via list) is not used
  std::vector<bool> not1 = all;
  not1[1] = false;
  p = BestLinkPath(RelayTestGraph(4, {{2, 1}, {1, 0}}), nodes, 2, 0, not1);
  EXPECT_FALSE(p.linked());
}

TEST(RelayLink, FewestHopsThenTheWidestWorstHop) {
  std::vector<LinkNode> nodes(5);
  for (auto& n : nodes) n.relay = true;
  const std::vector<bool> all(5, true);
  // 4 -> 1 -> 0 (worst hop 10 dB) against 4 -> 2 -> 0 (worst 25 dB): the wider
  LinkPath p = BestLinkPath(RelayTestGraph(5, {{4, 1}, {1, 0}, {4, 2}, {2, 0}}, {50, 10, 25, 30}), nodes, 4, 0, all);
  EXPECT_EQ(p.nodes, (std::vector<int>{4, 2, 0}));
  EXPECT_DOUBLE_EQ(p.margin_db, 25);
  // a chain of two relays when nothing shorter is up
  p = BestLinkPath(RelayTestGraph(5, {{4, 3}, {3, 2}, {2, 0}}), nodes, 4, 0, all);
  EXPECT_EQ(p.nodes, (std::vector<int>{4, 3, 2, 0}));
  // a hop in sight but with a negative margin is down
  p = BestLinkPath(RelayTestGraph(5, {{4, 0}}, {-1}), nodes, 4, 0, all);
  EXPECT_FALSE(p.linked());
}

TEST(RelayLink, TheGraphOverFlatGroundSeesEveryPairAndCountsTheirMargins) {
  std::vector<LinkNode> nodes(3);
  nodes[1].antenna = {1000, 0, 2};
  nodes[2].antenna = {0, 2000, 2};
  const LinkBudgetParams b;
  const LinkGraph g = BuildLinkGraph(nodes, b, nullptr, 0, 0);
  EXPECT_TRUE(g.up(0, 1) && g.up(1, 2) && g.up(2, 0));
  EXPECT_NEAR(g.margin_db[1], LinkMarginDb(b, std::hypot(1000.0, 2.0)), 1e-9);
  EXPECT_NEAR(g.margin_db[1 * 3 + 2], LinkMarginDb(b, std::hypot(1000.0, 2000.0)), 1e-9);
}

}  // namespace
}  // namespace selene::vehicle
