// Line of sight and terrain horizon over synthetic terrain with a known
// ridge: the switch between clear and blocked falls where the geometry says.
#include "selene/vehicle/sight.h"

#include <array>
#include <cmath>
#include <numbers>
#include <filesystem>

#include <gtest/gtest.h>

#include "selene/terrain/tile_cache.h"
#include "support.h"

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
    dir_ = selene_test::TempDir("cache");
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

namespace selene::vehicle {
namespace {

// On a sphere two masts of height h see each other up to 2 sqrt(2 R h) apart
// over flat ground (each sees the horizon at sqrt(2 R h)): on the Moon two
// 10 m masts to 11.79 km. A flat map frame without curvature sees forever.
TEST(SightOnSphere, MastsSeeEachOtherUpToTheirHorizonDistance) {
  terrain::GridGeometry g;
  g.width = 301;
  g.height = 41;
  g.spacing_x = g.spacing_y = 50.0;  // 15 km x 2 km
  terrain::HeightGrid grid(g);
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) grid.Set(i, j, 0.0f);
  const fs::path dir = selene_test::TempDir("sphere");
  terrain::WriteCache(grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 16 << 20);
  terrain::TerrainQuery q(&cache);
  constexpr double R = 1737400.0, h = 10.0;
  const double limit = 2 * std::sqrt(2 * R * h);  // 11.79 km
  const Eigen::Vector3d a(0, 1000, h);
  for (const double d : {0.9 * limit, 0.97 * limit}) {
    EXPECT_EQ(AntennaLineOfSight(&q, a, {d, 1000, h}, 0.0, R), Visibility::kVisible) << d;
    EXPECT_EQ(AntennaLineOfSight(&q, a, {d, 1000, h}, 0.0, 0.0), Visibility::kVisible) << d;
  }
  for (const double d : {1.03 * limit, 1.2 * limit}) {
    EXPECT_EQ(AntennaLineOfSight(&q, a, {d, 1000, h}, 0.0, R), Visibility::kBlocked) << d;
    EXPECT_EQ(AntennaLineOfSight(&q, a, {d, 1000, h}, 0.0, 0.0), Visibility::kVisible) << d;
  }
  // the Sun 0.05 deg up from 2 m over flat ground: flat, its ray clears
  // everything; on the sphere too (the ground falls away) -- and below the
  // mathematical horizon it never shows
  const double el = 0.05 * std::numbers::pi / 180;
  const std::array<double, 3> sun{std::cos(el), 0.0, std::sin(el)};
  EXPECT_TRUE(AboveTerrainHorizon(&q, {0, 1000, 2}, sun, 14000, R));
  EXPECT_TRUE(AboveTerrainHorizon(&q, {0, 1000, 2}, sun, 14000, 0.0));
  EXPECT_FALSE(AboveTerrainHorizon(&q, {0, 1000, 2}, {1, 0, -0.01}, 14000, R));
}

// A hill 300 m high at 8 km hides a Sun 1.5 deg up on a flat world
// (atan(300 / 8000) = 2.1 deg) but not on the Moon, where the hill's top
// lies d^2 / 2R = 18 m lower and the ray rises 1.5 deg: 300 - 18 = 282 m <
// 8000 tan(1.5 deg) + ... -- the closed form decides, see below.
TEST(SightOnSphere, CurvatureLowersADistantHill) {
  terrain::GridGeometry g;
  g.width = 241;
  g.height = 41;
  g.spacing_x = g.spacing_y = 50.0;  // 12 km x 2 km
  terrain::HeightGrid grid(g);
  constexpr double kHillX = 8000, kHillH = 300;
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i)
      grid.Set(i, j, static_cast<float>(std::abs(i * 50.0 - kHillX) < 101 ? kHillH : 0.0));
  const fs::path dir = selene_test::TempDir("hill");
  terrain::WriteCache(grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 16 << 20);
  terrain::TerrainQuery q(&cache);
  constexpr double R = 1737400.0;
  // the elevation at which the ray just grazes the hill's near edge (7.9 km),
  // flat and on the sphere
  const double d = kHillX - 100;
  const double flat_deg = std::atan(kHillH / d) * 180 / std::numbers::pi;
  const double sphere_deg = std::atan((kHillH - d * d / (2 * R)) / d) * 180 / std::numbers::pi;
  ASSERT_GT(flat_deg - sphere_deg, 0.1);
  const double mid_deg = 0.5 * (flat_deg + sphere_deg);
  const double e = mid_deg * std::numbers::pi / 180;
  const std::array<double, 3> sun{std::cos(e), 0.0, std::sin(e)};
  EXPECT_FALSE(AboveTerrainHorizon(&q, {0, 1000, 0.5}, sun, 12000, 0.0));
  EXPECT_TRUE(AboveTerrainHorizon(&q, {0, 1000, 0.5}, sun, 12000, R));
}

}  // namespace
}  // namespace selene::vehicle
