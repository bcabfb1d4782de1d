// The route planner on terrains whose traversable ground is known: a steep
// wall with one gap, a closed wall, a stop inside a steep-walled pit, and the
// stops file's errors.
#include "selene/vehicle/route_planner.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/terrain/tile_cache.h"
#include "support.h"

namespace selene::vehicle {
namespace {

namespace fs = std::filesystem;

// 2 km square, 10 m posts, flat, with a wall 50 m high across x = 1000 m
// (flanks of 45 deg) that is open for |y - gap_y| < 100 m (no gap: closed).
class WallTest : public ::testing::Test {
 protected:
  void Make(std::optional<double> gap_y, bool pit = false) {
    terrain::GridGeometry g;
    g.width = g.height = 201;
    g.spacing_x = g.spacing_y = 10.0;
    terrain::HeightGrid grid(g);
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i) {
        const double x = i * 10.0, y = j * 10.0;
        double z = std::max(0.0, 50.0 - std::abs(x - 1000.0));  // a ridge with 45 deg flanks
        if (gap_y && std::abs(y - *gap_y) < 100) z = 0;
        // a ring wall 200 m across around (300, 300): a pit
        if (pit && std::abs(std::hypot(x - 300, y - 300) - 100) < 25) z = 30;
        grid.Set(i, j, static_cast<float>(z));
      }
    dir_ = selene_test::TempDir("cache");
    terrain::WriteCache(grid, terrain::CacheIndex{}, dir_, 64);
    cache_ = std::make_unique<terrain::TileCache>(dir_, 16 << 20);
    q_ = std::make_unique<terrain::TerrainQuery>(cache_.get());
  }
  fs::path dir_;
  std::unique_ptr<terrain::TileCache> cache_;
  std::unique_ptr<terrain::TerrainQuery> q_;
};

TEST_F(WallTest, RouteGoesThroughTheGapAndNeverOverTheWall) {
  Make(1500.0);
  const PlannedRoute r = PlanRoute(q_.get(), {{{200, 200}}, {{1800, 200}}}, {0, 600}, {.max_slope_deg = 20, .cell_m = 20});
  ASSERT_FALSE(r.points.empty());
  EXPECT_EQ(r.stop_points.size(), 1u);
  EXPECT_EQ(r.points.back().dwell_s, 600);
  EXPECT_NEAR(r.points.back().x, 1800, 20);
  EXPECT_NEAR(r.points.back().y, 200, 20);
  // through the gap: the shortest way is two straight legs via (1000, ~1410),
  // 2 * hypot(800, 1210) = 2901 m; the grid's 8 directions add up to ~8 %
  EXPECT_GT(r.length_m, 2850);
  EXPECT_LT(r.length_m, 3300);
  bool through_gap = false;
  double prev_x = 200, prev_y = 200;
  for (const Waypoint& w : r.points) {
    // every leg crosses x = 1000 only inside the gap
    if ((prev_x - 1000) * (w.x - 1000) <= 0 && prev_x != w.x) {
      const double y = prev_y + (w.y - prev_y) * (1000 - prev_x) / (w.x - prev_x);
      EXPECT_NEAR(y, 1500, 100) << "a leg crosses the wall at y = " << y;
      through_gap = true;
    }
    prev_x = w.x;
    prev_y = w.y;
  }
  EXPECT_TRUE(through_gap);
  EXPECT_LE(r.max_cell_slope_deg, 20.0);
  EXPECT_GT(r.blocked_fraction, 0.02);
}

TEST_F(WallTest, ClosedWallHasNoRouteUnderTheLimit) {
  Make(std::nullopt);
  try {
    PlanRoute(q_.get(), {{{200, 200}}, {{1800, 200}}}, {0, 0}, {.max_slope_deg = 20, .cell_m = 20});
    FAIL() << "planned through a closed wall";
  } catch (const Error& e) {
    // the wall splits the ground in two: one of the stops is cut off from the
    // larger part (or, were both on it, the leg between them has no path)
    const std::string m = e.what();
    EXPECT_TRUE(m.find("joins the largest traversable region") != std::string::npos ||
                m.find("no path from stop 0 to stop 1 under 20 deg") != std::string::npos)
        << m;
  }
  // a steeper limit lets it over the 45 deg wall
  EXPECT_NO_THROW(PlanRoute(q_.get(), {{{200, 200}}, {{1800, 200}}}, {0, 0}, {.max_slope_deg = 50, .cell_m = 20}));
}

TEST_F(WallTest, StopInsideAPitMovesOutToTheConnectedGround) {
  Make(1500.0, true);
  // (300, 300) is the pit's floor: free ground, but walled in
  const PlannedRoute r = PlanRoute(q_.get(), {{{300, 300}}, {{1800, 200}}}, {0, 0}, {.max_slope_deg = 20, .cell_m = 20});
  EXPECT_GT(r.snapped_m[0], 100);  // out past the ring wall (inner radius 75 m, outer 125 m)
  EXPECT_LT(r.snapped_m[0], 30 * 20.0);
  EXPECT_LT(r.snapped_m[1], 15);
}

TEST(Stops, FileErrorsNameTheLine) {
  const fs::path f = selene_test::TempPath("route_stops.csv");
  std::ofstream(f) << "lat_deg,lon_deg,dwell_s,name\n-89.9,0,0,start\n-86,0,x,Malapert\n";
  try {
    LoadStops(f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/route_stops.csv:3: field 3 'x' is not a number"), std::string::npos)
        << e.what();
  }
  std::ofstream(f) << "-89.9,0,0,start\n-95,0,10\n";
  EXPECT_THROW(LoadStops(f), Error);
  std::ofstream(f) << "# one stop only\n-89.9,0,0\n";
  EXPECT_THROW(LoadStops(f), Error);
  std::ofstream(f) << "-89.9,0,0, Shackleton rim \n-86,0,3600\n";
  const auto s = LoadStops(f);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].name, "Shackleton rim");
  EXPECT_EQ(s[1].name, "stop 1");
  EXPECT_EQ(s[1].dwell_s, 3600);
}

}  // namespace
}  // namespace selene::vehicle
