#include "bench/bench_terrain.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_command.h"
#include "selene/runtime/check.h"
#include "selene/terrain/dem.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"

namespace selene::bench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// The surface every phase agrees on (float, as stored).
float Surface(int i, int j) {
  const double x = i, y = j;
  return static_cast<float>(40.0 * std::sin(x / 311.0) * std::cos(y / 197.0) + 3.0 * std::sin(x / 7.3 + y / 5.1) +
                            0.001 * (x + y));
}

void DropFromPageCache(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".bin") continue;
    const int fd = ::open(e.path().c_str(), O_RDONLY);
    if (fd < 0) continue;
    ::fdatasync(fd);
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
    ::close(fd);
  }
}

}  // namespace

int64_t PeakRssBytes() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmHWM:") {
      int64_t kb = 0;
      in >> kb;
      return kb * 1024;
    }
    std::getline(in, key);
  }
  return -1;
}

nlohmann::json BenchTerrainMake(int size, double spacing_m, const std::filesystem::path& out) {
  SELENE_THROW_UNLESS(size >= 64 && size <= 65536, "--size {}: expected 64..65536 posts", size);
  terrain::GridGeometry g;
  g.width = g.height = size;
  g.spacing_x = g.spacing_y = spacing_m;
  // A local polar stereographic frame on the Moon sphere, so the import
  // keeps the grid as it is (no reprojection).
  const std::string wkt =
      "PROJCS[\"Moon local\",GEOGCS[\"Moon 2000\",DATUM[\"D_Moon_2000\",SPHEROID[\"Moon_2000_IAU_IAG\",1737400.0,0.0]],"
      "PRIMEM[\"Reference_Meridian\",0.0],UNIT[\"Degree\",0.0174532925199433]],PROJECTION[\"Stereographic_North_Pole\"],"
      "PARAMETER[\"False_Easting\",0.0],PARAMETER[\"False_Northing\",0.0],PARAMETER[\"Central_Meridian\",0.0],"
      "PARAMETER[\"Standard_Parallel_1\",90.0],UNIT[\"Meter\",1.0]]";
  g.origin_x = -0.5 * size * spacing_m;
  g.origin_y = -60'000.0;
  const auto t0 = Clock::now();
  terrain::GeoTiffWriter writer(out, g, wkt, /*compress=*/false);
  terrain::GridGeometry sg = g;
  sg.height = 256;
  terrain::HeightGrid strip(sg);
  for (int j0 = 0; j0 < size; j0 += 256) {
    const int rows = std::min(256, size - j0);
    if (rows != strip.height()) {
      sg.height = rows;
      strip = terrain::HeightGrid(sg);
    }
    for (int r = 0; r < rows; ++r)
      for (int i = 0; i < size; ++i) strip.Set(i, r, Surface(i, j0 + r));
    writer.WriteRows(j0, strip);
  }
  writer.Close();
  const double s = Seconds(t0, Clock::now());
  const auto bytes = static_cast<double>(std::filesystem::file_size(out));
  return {{"phase", "make"}, {"size", size}, {"file_mb", bytes / 1e6}, {"seconds", s},
          {"peak_rss_mb", PeakRssBytes() / 1e6}};
}

nlohmann::json BenchTerrainImport(const std::filesystem::path& dem, const std::filesystem::path& cache) {
  const auto bytes = static_cast<double>(std::filesystem::file_size(dem));
  const auto t0 = Clock::now();
  const terrain::DemInfo info = terrain::ImportDem(dem, cache);
  const double s = Seconds(t0, Clock::now());
  uintmax_t cache_bytes = 0;
  for (const auto& e : std::filesystem::directory_iterator(cache)) cache_bytes += e.file_size();
  return {{"phase", "import"},
          {"source_mb", bytes / 1e6},
          {"cache_mb", static_cast<double>(cache_bytes) / 1e6},
          {"seconds", s},
          {"mb_per_s", bytes / 1e6 / s},
          {"valid_fraction", info.valid_fraction},
          {"peak_rss_mb", PeakRssBytes() / 1e6}};
}

nlohmann::json BenchTerrainTraverse(const std::filesystem::path& cache, int64_t budget_bytes) {
  const int64_t rss_before = PeakRssBytes();
  terrain::TileCache tiles(cache, budget_bytes);
  terrain::TerrainQuery q(&tiles);
  const terrain::GridGeometry g = tiles.index().levels[0].geometry;

  // A moving point: both diagonals, then the middle row and column,
  // prefetching 150 m around it every 25 posts and checking the height at
  // every post it passes. More tiles than the budget holds: the LRU evicts.
  const auto t0 = Clock::now();
  int64_t checked = 0, wrong = 0, no_data = 0;
  const int n = std::min(g.width, g.height);
  for (int pass = 0; pass < 4; ++pass) {
    for (int k = 0; k < n; ++k) {
      const int i = pass == 3 ? n / 2 : k;
      const int j = pass == 0 ? k : pass == 1 ? n - 1 - k : pass == 2 ? n / 2 : k;
      const double x = g.X(i), y = g.Y(j);
      if (k % 25 == 0) tiles.Prefetch(x, y, 150.0);
      const auto h = q.Height(x, y);
      ++checked;
      if (!h) {
        ++no_data;
      } else if (*h != Surface(i, j)) {
        ++wrong;
      }
    }
  }
  const double traverse_s = Seconds(t0, Clock::now());

  // Resident query time: random points inside one resident tile
  // neighbourhood, medians of 9 runs of 1 M queries.
  const double cx = g.X(g.width / 2), cy = g.Y(g.height / 2);
  tiles.Prefetch(cx, cy, 300.0);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> d(-250.0, 250.0);
  std::vector<double> px(1 << 20), py(1 << 20);
  for (size_t k = 0; k < px.size(); ++k) px[k] = cx + d(rng), py[k] = cy + d(rng);
  std::vector<double> runs;
  double sink = 0;
  for (int r = 0; r < 9; ++r) {
    const auto a = Clock::now();
    for (size_t k = 0; k < px.size(); ++k) sink += q.Height(px[k], py[k]).value_or(0.0);
    runs.push_back(Seconds(a, Clock::now()) * 1e9 / static_cast<double>(px.size()));
  }
  // The same along a path (the physics' pattern): consecutive points 1 cm apart.
  std::vector<double> path_runs;
  for (int r = 0; r < 9; ++r) {
    const auto a = Clock::now();
    for (int k = 0; k < (1 << 20); ++k) sink += q.Height(cx - 200 + k * 0.0004, cy + k * 0.0001).value_or(0.0);
    path_runs.push_back(Seconds(a, Clock::now()) * 1e9 / (1 << 20));
  }

  // Tile misses: tiles far from everything resident, cold (dropped from the
  // page cache) and warm (in the page cache, not in the tile cache).
  const auto& l0 = tiles.index().levels[0];
  std::vector<double> cold, warm;
  DropFromPageCache(cache);
  for (int k = 0; k < 15; ++k) {
    const int tx = (k * 7) % l0.tiles_x, ty = l0.tiles_y - 1 - (k * 3) % l0.tiles_y;
    terrain::TileCache fresh(cache, budget_bytes);
    const auto a = Clock::now();
    fresh.Get(0, tx, ty);
    cold.push_back(Seconds(a, Clock::now()) * 1e3);
    terrain::TileCache again(cache, budget_bytes);
    const auto b = Clock::now();
    again.Get(0, tx, ty);
    warm.push_back(Seconds(b, Clock::now()) * 1e3);
  }

  const terrain::TileCacheStats& st = tiles.stats();
  return {{"phase", "traverse"},
          {"budget_mb", static_cast<double>(budget_bytes) / 1e6},
          {"posts_checked", checked},
          {"posts_wrong", wrong},
          {"posts_no_data", no_data},
          {"traverse_seconds", traverse_s},
          {"tile_misses", st.misses},
          {"tiles_prefetched", st.prefetched},
          {"evictions", st.evictions},
          {"peak_resident_mb", static_cast<double>(st.peak_resident_bytes) / 1e6},
          {"peak_rss_mb", PeakRssBytes() / 1e6},
          {"rss_before_cache_mb", rss_before / 1e6},
          {"query_random_ns_median", Median(runs)},
          {"query_path_ns_median", Median(path_runs)},
          {"tile_miss_cold_ms_median", Median(cold)},
          {"tile_miss_warm_ms_median", Median(warm)},
          {"checksum", sink}};
}

}  // namespace selene::bench
