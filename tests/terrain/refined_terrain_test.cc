#include "selene/terrain/refined_terrain.h"

#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/terrain/tile_cache.h"
#include "support.h"

namespace selene::terrain {
namespace {

namespace fs = std::filesystem;

constexpr double kSpacing = 40.0;  // as the LSOS lunar DEM
constexpr int kPosts = 41;         // 1.6 km, tiles of 16 cells: borders at posts 16 and 32

class RefinedTerrainTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GridGeometry g;
    g.width = g.height = kPosts;
    g.spacing_x = g.spacing_y = kSpacing;
    g.origin_x = 5000;
    g.origin_y = -2000;
    grid_ = HeightGrid(g);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 1.5);
    for (int j = 0; j < kPosts; ++j)
      for (int i = 0; i < kPosts; ++i)
        grid_.Set(i, j, static_cast<float>(20 * std::sin(i / 6.0) * std::cos(j / 9.0) + noise(rng)));
    // one directory per test: ctest runs tests in parallel processes
    dir_ = selene_test::TempDir("cache");
    WriteCache(grid_, CacheIndex{}, dir_, 16);
    cache_ = std::make_unique<TileCache>(dir_, 64 << 20);
    query_ = std::make_unique<TerrainQuery>(cache_.get());
  }
  double X(double i) const { return grid_.geometry().X(i); }
  double Y(double j) const { return grid_.geometry().Y(j); }

  HeightGrid grid_;
  fs::path dir_;
  std::unique_ptr<TileCache> cache_;
  std::unique_ptr<TerrainQuery> query_;
};

TEST_F(RefinedTerrainTest, KeepsTheSourceHeightsAtTheSourcePosts) {
  RefinedTerrain t(query_.get(), {});
  double worst = 0;
  for (int j = 0; j < kPosts; ++j) {
    for (int i = 0; i < kPosts; ++i) {
      const auto h = t.Height(X(i), Y(j));
      ASSERT_TRUE(h.has_value());
      worst = std::max(worst, std::abs(*h - grid_.z(i, j)));
    }
  }
  EXPECT_LT(worst, 0.01);  // the bound; in fact float rounding only
  EXPECT_LT(worst, 1e-4);
}

TEST_F(RefinedTerrainTest, AddsDetailBetweenPosts) {
  RefinedTerrain t(query_.get(), {});
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(1.0, kPosts - 2.0);
  double sum2 = 0;
  int n = 0;
  for (int k = 0; k < 4000; ++k) {
    const double x = X(u(rng)), y = Y(u(rng));
    const double d = *t.Height(x, y) - *t.BaseHeight(x, y);
    sum2 += d * d;
    ++n;
  }
  // at least the fBm's own RMS (2 % of 40 m = 0.8 m at the coarsest octave)
  EXPECT_GT(std::sqrt(sum2 / n), 0.5);
  EXPECT_LT(std::sqrt(sum2 / n), 5.0);
}

// Across a tile border the surface must not step, and (without the sharp
// crater rims and rock edges) its slope must not jump either.
TEST_F(RefinedTerrainTest, NoSeamsAtTileBorders) {
  RefinedTerrain full(query_.get(), {});
  RefinementParams smooth_params;
  smooth_params.crater_density_c = 0;
  smooth_params.rock_density_scale = 0;
  RefinedTerrain smooth(query_.get(), smooth_params);
  constexpr double kEps = 1e-6, kDelta = 1e-5;
  double worst_step = 0, worst_kink = 0, worst_kink_inside = 0;
  for (const double border : {16.0, 32.0}) {
    for (int k = 0; k < 400; ++k) {
      const double along = 1.0 + k * (kPosts - 3.0) / 400.0 + 0.0137;
      // a vertical border (x = const) and a horizontal one (y = const)
      for (int dir = 0; dir < 2; ++dir) {
        const auto at = [&](RefinedTerrain& t, double off) {
          return dir == 0 ? *t.Height(X(border) + off, Y(along)) : *t.Height(X(along), Y(border) + off);
        };
        worst_step = std::max(worst_step, std::abs(at(full, kEps) - at(full, -kEps)));
        const double left = (at(smooth, 0) - at(smooth, -kDelta)) / kDelta;
        const double right = (at(smooth, kDelta) - at(smooth, 0)) / kDelta;
        worst_kink = std::max(worst_kink, std::abs(right - left));
        // the same measure half a tile away, as the reference for "smooth"
        const double in_l = (at(smooth, 8 * kSpacing) - at(smooth, 8 * kSpacing - kDelta)) / kDelta;
        const double in_r = (at(smooth, 8 * kSpacing + kDelta) - at(smooth, 8 * kSpacing)) / kDelta;
        worst_kink_inside = std::max(worst_kink_inside, std::abs(in_r - in_l));
      }
    }
  }
  EXPECT_LT(worst_step, 1e-4);
  EXPECT_LT(worst_kink, 5e-3);
  EXPECT_LT(worst_kink, 3 * worst_kink_inside + 1e-3);
}

TEST_F(RefinedTerrainTest, SameSeedSameDetailOtherSeedOtherDetail) {
  RefinementParams a;
  a.seed = 42;
  RefinementParams b = a;
  b.seed = 43;
  RefinedTerrain t1(query_.get(), a), t2(query_.get(), a), t3(query_.get(), b);
  int differ = 0;
  for (int k = 0; k < 500; ++k) {
    const double x = X(1 + k * 0.071), y = Y(2 + k * 0.053);
    ASSERT_EQ(*t1.Height(x, y), *t2.Height(x, y));
    differ += *t1.Height(x, y) != *t3.Height(x, y);
  }
  EXPECT_GT(differ, 450);
}

TEST_F(RefinedTerrainTest, DetailIsMarkedAndCanBeSwitchedOff) {
  RefinementParams off;
  off.enabled = false;
  RefinedTerrain plain(query_.get(), off), refined(query_.get(), {});
  const double x = X(10.3), y = Y(20.7);
  EXPECT_EQ(*plain.Height(x, y), *plain.BaseHeight(x, y));
  EXPECT_EQ(plain.Detail(x, y), 0.0);
  const HeightGrid wp = plain.Window(x, y, 2, 2, 0.05), wr = refined.Window(x, y, 2, 2, 0.05);
  EXPECT_EQ(wp.width(), 81);
  EXPECT_EQ(wp.flags(40, 40), kValid);
  EXPECT_EQ(wr.flags(40, 40), kValid | kSynthetic);
  EXPECT_NEAR(wr.z(40, 40), *refined.Height(x, y), 1e-4);
}

TEST_F(RefinedTerrainTest, HolesStayHoles) {
  grid_.SetMissing(20, 20);
  WriteCache(grid_, CacheIndex{}, dir_, 16);
  TileCache cache(dir_, 64 << 20);
  TerrainQuery q(&cache);
  RefinedTerrain t(&q, {});
  EXPECT_FALSE(t.Height(X(20.5), Y(20.5)).has_value());
  EXPECT_FALSE(t.Height(X(21.5), Y(19.5)).has_value());  // the hole is in its 4x4 support
  EXPECT_TRUE(t.Height(X(23.5), Y(23.5)).has_value());
}

TEST_F(RefinedTerrainTest, BadParamsNameTheParameter) {
  RefinementParams p;
  p.clearance = 0.7;
  try {
    RefinedTerrain t(query_.get(), p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "refinement clearance 0.7 must lie in (0, 0.5) spacings");
  }
}

}  // namespace
}  // namespace selene::terrain
