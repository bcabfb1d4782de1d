// Line of sight and terrain horizon over synthetic terrain with a known
// ridge: the switch between clear and blocked falls where the geometry says.
#include "selene/vehicle/sight.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "selene/terrain/tile_cache.h"

namespace selene::vehicle {
namespace {

namespace fs = std::filesystem;
using terrain::Visibility;

constexpr double kRidgeX = 50.0, kRidgeH = 5.0;

// Flat ground at z = 0 with a ridge along y: a triangular peak of 5 m at
// x = 50 m, flanks 2 m wide; posts every 1 m.
class RidgeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    terrain::GridGeometry g;
    g.width = 121;
    g.height = 41;
    terrain::HeightGrid grid(g);
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i)
        grid.Set(i, j, static_cast<float>(std::max(0.0, kRidgeH * (1 - std::abs(i - kRidgeX) / 2.0))));
    dir_ = fs::path(::testing::TempDir()) / "selene_sight_test" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    terrain::WriteCache(grid, terrain::CacheIndex{}, dir_, 32);
    cache_ = std::make_unique<terrain::TileCache>(dir_, 16 << 20);
    q_ = std::make_unique<terrain::TerrainQuery>(cache_.get());
  }
  fs::path dir_;
  std::unique_ptr<terrain::TileCache> cache_;
  std::unique_ptr<terrain::TerrainQuery> q_;
};

// Rover antenna at (10, 20, 20 m), base antenna 1 m above flat ground at
// x beyond the ridge: the line's height over the peak is
// 20 - 19 * 40 / (x - 10), so it clears the peak (plus clearance c) once
// x > 10 + 19 * 40 / (15 - c), and is blocked nearer the ridge.
TEST_F(RidgeTest, BlockedAndClearSwitchWhereTheGeometrySays) {
  const Eigen::Vector3d rover(10, 20, 20);
  for (const double clearance : {0.0, 1.0}) {
    const double expect = 10 + 19.0 * (kRidgeX - 10) / (20 - kRidgeH - clearance);
    double first_clear = -1;
    for (double x = 51; x <= 110; x += 0.05) {
      const Visibility v = AntennaLineOfSight(q_.get(), rover, Eigen::Vector3d(x, 20, 1), clearance);
      ASSERT_NE(v, Visibility::kNoData);
      if (first_clear < 0 && v == Visibility::kVisible) first_clear = x;
      if (first_clear >= 0) {
        EXPECT_EQ(v, Visibility::kVisible) << "blocked again at x = " << x;
      }
    }
    EXPECT_NEAR(first_clear, expect, 1.0) << "clearance " << clearance;  // within one post
  }
}

// The Sun due east of a point 10 m west of the ridge foot rises over the
// ridge at elevation atan(5 / 10) (the peak 10 m away... from x = 40: 10 m).
TEST_F(RidgeTest, SunRisesOverTheRidgeAtTheGeometricAngle) {
  const Eigen::Vector3d point(40, 20, 0.01);
  double first_visible = -1;
  for (double e_deg = 0.1; e_deg < 60; e_deg += 0.05) {
    const double e = e_deg * M_PI / 180;
    if (AboveTerrainHorizon(q_.get(), point, {std::cos(e), 0, std::sin(e)}, 1000)) {
      first_visible = e_deg;
      break;
    }
  }
  const double expect = std::atan((kRidgeH - 0.01) / (kRidgeX - 40)) * 180 / M_PI;
  // one post of position at the peak is atan(5/9) - atan(5/10) ~ 2.4 deg
  EXPECT_NEAR(first_visible, expect, 0.5);
  // due west nothing blocks: visible as soon as it is up
  EXPECT_TRUE(AboveTerrainHorizon(q_.get(), point, {-std::cos(0.01), 0, std::sin(0.01)}, 1000));
  EXPECT_FALSE(AboveTerrainHorizon(q_.get(), point, {1, 0, -0.01}, 1000));
}

}  // namespace
}  // namespace selene::vehicle
