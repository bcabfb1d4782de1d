#include "selene/terrain/tile_cache.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/terrain/terrain_query.h"
#include "support.h"

namespace selene::terrain {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  // one directory per test: ctest runs tests in parallel processes
  const fs::path d = selene_test::TempPath(name);
  fs::remove_all(d);
  return d;
}

// A smooth analytic surface sampled on a grid.
HeightGrid Analytic(int w, int h, double spacing) {
  GridGeometry g;
  g.width = w;
  g.height = h;
  g.spacing_x = g.spacing_y = spacing;
  g.origin_x = 1000.0;
  g.origin_y = -500.0;
  HeightGrid grid(g);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i)
      grid.Set(i, j, static_cast<float>(3 * std::sin(0.11 * i) + 2 * std::cos(0.07 * j) + 0.01 * i * j));
  return grid;
}

TEST(TileCache, QueriesMatchTheSourceGridAcrossTileBorders) {
  const HeightGrid grid = Analytic(100, 70, 0.5);
  const fs::path dir = TempDir("match");
  WriteCache(grid, CacheIndex{}, dir, 16);
  TileCache cache(dir, 16 << 20);
  EXPECT_EQ(cache.index().levels[0].tiles_x, 7);  // 99 cells / 16
  EXPECT_EQ(cache.index().levels[0].tiles_y, 5);  // 69 cells / 16
  TerrainQuery q(&cache);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(grid.geometry().X(0), grid.geometry().X(99));
  std::uniform_real_distribution<double> uy(grid.geometry().Y(0), grid.geometry().Y(69));
  for (int k = 0; k < 20000; ++k) {
    const double x = ux(rng), y = uy(rng);
    const auto h = q.Height(x, y);
    ASSERT_TRUE(h.has_value());
    ASSERT_NEAR(*h, *grid.Sample(x, y), 1e-9) << x << "," << y;
  }
  // exactly on tile borders and the far edges
  for (int i : {0, 16, 32, 48, 64, 80, 96, 99}) {
    for (int j : {0, 16, 32, 48, 64, 69}) {
      const auto h = q.Height(grid.geometry().X(i), grid.geometry().Y(j));
      ASSERT_TRUE(h.has_value()) << i << "," << j;
      EXPECT_NEAR(*h, grid.z(i, j), 1e-6);
    }
  }
  EXPECT_FALSE(q.Height(grid.geometry().X(-0.01), grid.geometry().Y(5)).has_value());
  EXPECT_FALSE(q.Height(grid.geometry().X(5), grid.geometry().Y(69.01)).has_value());
}

TEST(TileCache, PyramidLevelsHalveAndSmooth) {
  const HeightGrid grid = Analytic(129, 129, 1.0);
  const fs::path dir = TempDir("pyramid");
  WriteCache(grid, CacheIndex{}, dir, 32);
  const CacheIndex index = ReadCacheIndex(dir);
  ASSERT_EQ(index.levels.size(), 3u);  // 128, 64, 32 cells
  EXPECT_EQ(index.levels[1].geometry.width, 65);
  EXPECT_DOUBLE_EQ(index.levels[1].geometry.spacing_x, 2.0);
  EXPECT_DOUBLE_EQ(index.levels[2].geometry.spacing_x, 4.0);
  EXPECT_EQ(index.levels[2].tiles_x, 1);
  TileCache cache(dir, 16 << 20);
  TerrainQuery q(&cache);
  // level 1 post (i, j) = tent [1 2 1]^2 / 16 of level 0 around (2i, 2j)
  for (int j = 1; j < 64; j += 7) {
    for (int i = 1; i < 64; i += 5) {
      double expect = 0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
          expect += (di ? 1 : 2) * (dj ? 1 : 2) / 16.0 * grid.z(2 * i + di, 2 * j + dj);
      const auto& g1 = index.levels[1].geometry;
      EXPECT_NEAR(*q.Height(g1.X(i), g1.Y(j), 1), expect, 1e-5);
    }
  }
}

TEST(TileCache, LruBudgetEvictsAndNeverReadsAResidentTileTwice) {
  const HeightGrid grid = Analytic(129, 129, 1.0);
  const fs::path dir = TempDir("lru");
  WriteCache(grid, CacheIndex{}, dir, 16);  // 8 x 8 tiles of 17^2 posts
  const int64_t tile_bytes = 17 * 17 * 5;
  TileCache cache(dir, 3 * tile_bytes);
  for (int round = 0; round < 5; ++round) {
    for (int tx = 0; tx < 3; ++tx) ASSERT_NE(cache.Get(0, tx, 0), nullptr);
  }
  EXPECT_EQ(cache.stats().misses, 3);
  EXPECT_EQ(cache.stats().hits, 12);
  EXPECT_EQ(cache.stats().evictions, 0);
  cache.Get(0, 3, 0);  // evicts the least recently used: (0, 0)
  EXPECT_EQ(cache.stats().evictions, 1);
  EXPECT_FALSE(cache.Resident(0, 0, 0));
  EXPECT_TRUE(cache.Resident(0, 1, 0));
  EXPECT_LE(cache.stats().peak_resident_bytes, 3 * tile_bytes);
  EXPECT_EQ(cache.Get(0, 8, 0), nullptr);
  EXPECT_EQ(cache.Get(5, 0, 0), nullptr);
}

TEST(TileCache, PrefetchLoadsAroundAPoint) {
  const HeightGrid grid = Analytic(129, 129, 1.0);
  const fs::path dir = TempDir("prefetch");
  WriteCache(grid, CacheIndex{}, dir, 16);
  TileCache cache(dir, 64 << 20);
  const GridGeometry& g = grid.geometry();
  cache.Prefetch(g.X(40), g.Y(40), 10.0);  // posts 30..50 -> tiles 1..3
  EXPECT_EQ(cache.stats().prefetched, 9);
  TerrainQuery q(&cache);
  ASSERT_TRUE(q.HeightResident(g.X(35), g.Y(45)).has_value());
  q.Height(g.X(35), g.Y(45));
  EXPECT_EQ(cache.stats().misses, 0);
  cache.Prefetch(g.X(40), g.Y(40), 10.0);
  EXPECT_EQ(cache.stats().prefetched, 9);  // nothing read twice
}

TEST(TileCache, PrefetchNeverEvictsWhatItLoads) {
  const HeightGrid grid = Analytic(129, 129, 1.0);
  const fs::path dir = TempDir("prefetch_bounded");
  WriteCache(grid, CacheIndex{}, dir, 16);
  TileCache cache(dir, 3 * 17 * 17 * 5);  // room for three tiles
  const GridGeometry& g = grid.geometry();
  cache.Prefetch(g.X(40), g.Y(40), 30.0);  // asks for 5 x 5 tiles
  EXPECT_EQ(cache.stats().prefetched, 3);
  EXPECT_EQ(cache.stats().evictions, 0);
  EXPECT_TRUE(cache.Resident(0, 2, 2));  // the tile under the point, nearest first
}

TEST(TileCache, ResidentQueryFallsBackToACoarserLevel) {
  const HeightGrid grid = Analytic(129, 129, 1.0);
  const fs::path dir = TempDir("resident");
  WriteCache(grid, CacheIndex{}, dir, 16);
  TileCache cache(dir, 64 << 20);
  TerrainQuery q(&cache);
  const GridGeometry& g = grid.geometry();
  EXPECT_FALSE(q.HeightResident(g.X(70), g.Y(70)).has_value());
  cache.Prefetch(g.X(70), g.Y(70), 1.0, 2);
  int level = -1;
  EXPECT_TRUE(q.HeightResident(g.X(70), g.Y(70), &level).has_value());
  EXPECT_EQ(level, 2);
  EXPECT_EQ(cache.stats().misses, 0);
}

TEST(TileCache, BadCachesAreRefused) {
  const fs::path missing = TempDir("missing");
  try {
    TileCache c(missing, 1 << 20);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": not a terrain cache (no index.json)");
  }
  const HeightGrid grid = Analytic(40, 40, 1.0);
  const fs::path dir = TempDir("truncated");
  WriteCache(grid, CacheIndex{}, dir, 16);
  fs::resize_file(dir / "level_0.bin", 1000);
  try {
    TileCache c(dir, 1 << 20);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("level_0.bin: truncated or wrong size"), std::string::npos) << e.what();
  }
  {
    // a readable index with a nonsense tile size
    std::ifstream in(dir / "index.json");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::string from = "\"tile_size\": 16";
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, from.size(), "\"tile_size\": 0");
    std::ofstream(dir / "index.json") << text;
    try {
      TileCache c(dir, 1 << 20);
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("tile_size 0 is out of range 8..4096"), std::string::npos) << e.what();
    }
  }
  std::ofstream(dir / "index.json") << "{ \"format\": \"selene-terrain-cache\", \"version\": 1, \"tile_size\": ";
  try {
    TileCache c(dir, 1 << 20);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index.json: corrupt cache index"), std::string::npos) << e.what();
  }
}

// Plane z = a x + b y + c: normals, slopes, rays and sight lines in closed form.
class PlaneTest : public ::testing::Test {
 protected:
  static constexpr double kA = 0.2, kB = -0.1, kC = 5.0;
  void SetUp() override {
    GridGeometry g;
    g.width = g.height = 101;
    g.spacing_x = g.spacing_y = 1.0;
    HeightGrid grid(g);
    for (int j = 0; j < 101; ++j)
      for (int i = 0; i < 101; ++i) grid.Set(i, j, static_cast<float>(kA * i + kB * j + kC));
    // a wall along x = 60 and a hole at x = 80..81
    for (int j = 0; j < 101; ++j) grid.Set(60, j, static_cast<float>(kA * 60 + kB * j + kC + 20));
    for (int j = 0; j < 101; ++j) grid.SetMissing(80, j);
    dir_ = TempDir("plane");
    WriteCache(grid, CacheIndex{}, dir_, 32);
    cache_ = std::make_unique<TileCache>(dir_, 64 << 20);
    q_ = std::make_unique<TerrainQuery>(cache_.get());
  }
  fs::path dir_;
  std::unique_ptr<TileCache> cache_;
  std::unique_ptr<TerrainQuery> q_;
};

TEST_F(PlaneTest, NormalAndSlope) {
  const auto n = q_->Normal(20.3, 40.7);
  ASSERT_TRUE(n.has_value());
  const Eigen::Vector3d expect = Eigen::Vector3d(-kA, -kB, 1).normalized();
  EXPECT_NEAR((*n - expect).norm(), 0, 1e-6);
  EXPECT_NEAR(*q_->Slope(20.3, 40.7), std::atan(std::hypot(kA, kB)), 1e-6);
  EXPECT_FALSE(q_->Normal(80.5, 10).has_value());
}

TEST_F(PlaneTest, RaycastHitsThePlaneWhereTheAlgebraSays) {
  const Eigen::Vector3d o(10, 10, 30), d(1, 0.5, -1);
  // o + t d on z = a x + b y + c: t = (o.z - a o.x - b o.y - c) / (a d.x + b d.y - d.z)
  const double t = (o.z() - kA * o.x() - kB * o.y() - kC) / (kA * d.x() + kB * d.y() - d.z());
  const RayHit h = q_->Raycast(o, d, 100);
  ASSERT_EQ(h.result, RayResult::kHit);
  EXPECT_NEAR(h.distance, t * d.norm(), 1e-6);
  EXPECT_NEAR((h.point - (o + t * d)).norm(), 0, 1e-6);
  EXPECT_EQ(q_->Raycast(o, Eigen::Vector3d(0, 0, 1), 50).result, RayResult::kMiss);
}

// A ray of any length, even infinite, still meets the wall at x = 60.
TEST_F(PlaneTest, LongRaysStillHitAndThenLeave) {
  const Eigen::Vector3d o(10, 50, kA * 10 + kB * 50 + kC + 2);
  for (const double max : {100.0, 1e4, 1e10, std::numeric_limits<double>::infinity()}) {
    // parallel to the plane, 2 m above it, until the wall
    const RayHit h = q_->Raycast(o, Eigen::Vector3d(1, 0, kA), max);
    ASSERT_EQ(h.result, RayResult::kHit) << max;
    EXPECT_NEAR(h.point.x(), 59.0, 1.0) << max;
  }
  // upward and away: leaves the terrain, a miss at the edge
  const RayHit up = q_->Raycast(o, Eigen::Vector3d(-1, 0, 1), std::numeric_limits<double>::infinity());
  EXPECT_EQ(up.result, RayResult::kMiss);
  EXPECT_TRUE(std::isfinite(up.distance));
}

TEST_F(PlaneTest, LineOfSightOverWallAndHole) {
  const auto ground = [](double x, double y) { return kA * x + kB * y + kC; };
  const Eigen::Vector3d a(50, 50, ground(50, 50) + 2), b(70, 50, ground(70, 50) + 2);
  const SightLine blocked = q_->LineOfSight(a, b);
  EXPECT_EQ(blocked.visibility, Visibility::kBlocked);
  EXPECT_NEAR(blocked.blocked_at.x(), 59.0, 1.0);
  const Eigen::Vector3d a_high(50, 50, ground(50, 50) + 40), b_high(70, 50, ground(70, 50) + 40);
  EXPECT_EQ(q_->LineOfSight(a_high, b_high).visibility, Visibility::kVisible);
  const Eigen::Vector3d c(70, 50, ground(70, 50) + 2), d(90, 50, ground(90, 50) + 2);
  EXPECT_EQ(q_->LineOfSight(c, d).visibility, Visibility::kNoData);
}

TEST_F(PlaneTest, WindowIsAlignedAndMarksOutsideAsMissing) {
  const HeightGrid w = q_->Window(2.0, 50.0, 5.0, 3.0);
  EXPECT_EQ(w.width(), 11);
  EXPECT_EQ(w.height(), 7);
  EXPECT_DOUBLE_EQ(w.geometry().origin_x, -3.0);
  EXPECT_FALSE(w.valid(0, 0));  // x = -3 is outside
  EXPECT_TRUE(w.valid(3, 0));   // x = 0
  EXPECT_FLOAT_EQ(w.z(5, 3), static_cast<float>(kA * 2 + kB * 50 + kC));
}

}  // namespace
}  // namespace selene::terrain
