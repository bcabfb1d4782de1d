#include "selene/terrain/tile_cache.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "selene/runtime/check.h"

namespace selene::terrain {
namespace {

constexpr const char* kFormat = "selene-terrain-cache";
constexpr int kVersion = 1;

size_t RecordBytes(int tile_size) {
  const size_t n = static_cast<size_t>(tile_size + 1) * (tile_size + 1);
  return n * sizeof(float) + n;
}

int TilesFor(int posts, int tile_size) { return std::max(1, (posts - 1 + tile_size - 1) / tile_size); }

// One level coarser: every other post, a 3x3 tent over the valid posts;
// valid only where the post under it is valid, so holes stay holes.
HeightGrid Coarsen(const HeightGrid& fine) {
  const GridGeometry& f = fine.geometry();
  GridGeometry c = f;
  c.width = (f.width - 1) / 2 + 1;
  c.height = (f.height - 1) / 2 + 1;
  c.spacing_x *= 2;
  c.spacing_y *= 2;
  HeightGrid coarse(c);
  static constexpr double kW[3] = {0.25, 0.5, 0.25};
  for (int j = 0; j < c.height; ++j) {
    for (int i = 0; i < c.width; ++i) {
      const int fi = 2 * i, fj = 2 * j;
      if (!fine.valid(fi, fj)) continue;
      double sum = 0, wsum = 0;
      uint8_t flags = kValid;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int x = fi + di, y = fj + dj;
          if (x < 0 || y < 0 || x >= f.width || y >= f.height || !fine.valid(x, y)) continue;
          const double w = kW[di + 1] * kW[dj + 1];
          sum += w * fine.z(x, y);
          wsum += w;
          flags |= fine.flags(x, y) & (kFilled | kSynthetic);
        }
      }
      coarse.Set(i, j, static_cast<float>(sum / wsum), flags);
    }
  }
  return coarse;
}

nlohmann::json GeometryJson(const GridGeometry& g) {
  return {{"width", g.width},         {"height", g.height},     {"spacing_x", g.spacing_x},
          {"spacing_y", g.spacing_y}, {"origin_x", g.origin_x}, {"origin_y", g.origin_y}};
}

void WriteLevel(const HeightGrid& grid, int tile_size, const std::filesystem::path& file, CacheLevel* level) {
  const int posts = tile_size + 1;
  level->geometry = grid.geometry();
  level->tiles_x = TilesFor(grid.width(), tile_size);
  level->tiles_y = TilesFor(grid.height(), tile_size);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: cannot create the cache file", file.string());
  std::vector<float> z(static_cast<size_t>(posts) * posts);
  std::vector<uint8_t> flags(z.size());
  for (int ty = 0; ty < level->tiles_y; ++ty) {
    for (int tx = 0; tx < level->tiles_x; ++tx) {
      for (int b = 0; b < posts; ++b) {
        for (int a = 0; a < posts; ++a) {
          const int i = tx * tile_size + a, j = ty * tile_size + b;
          const size_t k = static_cast<size_t>(b) * posts + a;
          if (i < grid.width() && j < grid.height() && grid.valid(i, j)) {
            z[k] = grid.z(i, j);
            flags[k] = grid.flags(i, j);
          } else {
            z[k] = std::numeric_limits<float>::quiet_NaN();
            flags[k] = 0;
          }
        }
      }
      out.write(reinterpret_cast<const char*>(z.data()), static_cast<std::streamsize>(z.size() * sizeof(float)));
      out.write(reinterpret_cast<const char*>(flags.data()), static_cast<std::streamsize>(flags.size()));
    }
  }
  SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: write failed (disk full?)", file.string());
}

std::string LevelFile(int level) { return "level_" + std::to_string(level) + ".bin"; }

}  // namespace

void WriteCache(const HeightGrid& grid, const CacheIndex& metadata, const std::filesystem::path& dir,
                int tile_size) {
  SELENE_THROW_UNLESS(tile_size >= 8 && tile_size <= 4096, "tile size {} out of range 8..4096", tile_size);
  SELENE_THROW_UNLESS(grid.width() >= 2 && grid.height() >= 2, "a terrain cache needs at least 2x2 posts");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  SELENE_THROW_UNLESS(!ec, "{}: cannot create the cache directory ({})", dir.string(), ec.message());
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("level_", 0) == 0 || name == "index.json") std::filesystem::remove(e.path());
  }

  CacheIndex index = metadata;
  index.tile_size = tile_size;
  index.levels.clear();
  index.valid_fraction = grid.ValidFraction();
  const HeightGrid* current = &grid;
  HeightGrid coarser;
  for (int level = 0;; ++level) {
    CacheLevel l;
    WriteLevel(*current, tile_size, dir / LevelFile(level), &l);
    index.levels.push_back(l);
    if (l.tiles_x == 1 && l.tiles_y == 1) break;
    coarser = Coarsen(*current);
    current = &coarser;
  }

  nlohmann::json j = {{"format", kFormat},
                      {"version", kVersion},
                      {"tile_size", tile_size},
                      {"crs_wkt", index.crs_wkt},
                      {"source", index.source},
                      {"valid_fraction", index.valid_fraction},
                      {"min_z", index.min_z},
                      {"max_z", index.max_z},
                      {"filled", index.filled},
                      {"synthetic", index.synthetic},
                      {"ground_width_m", index.ground_width_m},
                      {"ground_height_m", index.ground_height_m},
                      {"levels", nlohmann::json::array()}};
  for (size_t k = 0; k < index.levels.size(); ++k) {
    j["levels"].push_back({{"file", LevelFile(static_cast<int>(k))},
                           {"geometry", GeometryJson(index.levels[k].geometry)},
                           {"tiles_x", index.levels[k].tiles_x},
                           {"tiles_y", index.levels[k].tiles_y}});
  }
  // index.json last: a cache without it is incomplete and refused.
  std::ofstream(dir / "index.json") << j.dump(2) << "\n";
}

CacheIndex ReadCacheIndex(const std::filesystem::path& dir) {
  const auto file = dir / "index.json";
  std::ifstream in(file);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: not a terrain cache (no index.json)", dir.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
    SELENE_THROW_UNLESS(j.value("format", "") == kFormat, "{}: not a Selene terrain cache index", file.string());
    SELENE_THROW_UNLESS(j.at("version").get<int>() == kVersion, "{}: cache version {} is not {}", file.string(),
                        j.at("version").get<int>(), kVersion);
    CacheIndex index;
    index.tile_size = j.at("tile_size").get<int>();
    index.crs_wkt = j.at("crs_wkt").get<std::string>();
    index.source = j.at("source").get<std::string>();
    index.valid_fraction = j.at("valid_fraction").get<double>();
    index.min_z = j.at("min_z").get<double>();
    index.max_z = j.at("max_z").get<double>();
    index.filled = j.at("filled").get<bool>();
    index.synthetic = j.at("synthetic").get<bool>();
    index.ground_width_m = j.at("ground_width_m").get<double>();
    index.ground_height_m = j.at("ground_height_m").get<double>();
    for (const auto& l : j.at("levels")) {
      CacheLevel level;
      const auto& g = l.at("geometry");
      level.geometry.width = g.at("width").get<int>();
      level.geometry.height = g.at("height").get<int>();
      level.geometry.spacing_x = g.at("spacing_x").get<double>();
      level.geometry.spacing_y = g.at("spacing_y").get<double>();
      level.geometry.origin_x = g.at("origin_x").get<double>();
      level.geometry.origin_y = g.at("origin_y").get<double>();
      level.tiles_x = l.at("tiles_x").get<int>();
      level.tiles_y = l.at("tiles_y").get<int>();
      SELENE_THROW_UNLESS(level.tiles_x == TilesFor(level.geometry.width, index.tile_size) &&
                              level.tiles_y == TilesFor(level.geometry.height, index.tile_size),
                          "{}: level {} tile counts do not match its size", file.string(), index.levels.size());
      index.levels.push_back(level);
    }
    SELENE_THROW_UNLESS(!index.levels.empty(), "{}: the cache has no levels", file.string());
    return index;
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: corrupt cache index: {}", file.string(), e.what()));
  }
}

TileCache::TileCache(const std::filesystem::path& dir, int64_t budget_bytes)
    : dir_(dir), index_(ReadCacheIndex(dir)), budget_(budget_bytes) {
  SELENE_THROW_UNLESS(budget_bytes >= static_cast<int64_t>(RecordBytes(index_.tile_size)),
                      "tile cache budget {} B is smaller than one tile ({} B)", budget_bytes,
                      RecordBytes(index_.tile_size));
  const size_t rec = RecordBytes(index_.tile_size);
  for (size_t level = 0; level < index_.levels.size(); ++level) {
    const auto file = dir / LevelFile(static_cast<int>(level));
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      for (int f : fds_) ::close(f);
      throw Error(fmt::format("{}: cannot open ({})", file.string(), std::strerror(errno)));
    }
    fds_.push_back(fd);
    const auto& l = index_.levels[level];
    const auto expected = static_cast<uintmax_t>(l.tiles_x) * l.tiles_y * rec;
    std::error_code ec;
    if (std::filesystem::file_size(file, ec) != expected) {
      for (int f : fds_) ::close(f);
      throw Error(fmt::format("{}: truncated or wrong size (expected {} bytes)", file.string(), expected));
    }
  }
}

TileCache::~TileCache() {
  for (int fd : fds_) ::close(fd);
}

bool TileCache::Resident(int level, int tx, int ty) const { return map_.count(Key(level, tx, ty)) > 0; }

std::shared_ptr<const Tile> TileCache::Load(int level, int tx, int ty) {
  const auto& l = index_.levels[level];
  const int ts = index_.tile_size;
  auto tile = std::make_shared<Tile>();
  tile->level = level;
  tile->tx = tx;
  tile->ty = ty;
  tile->posts = ts + 1;
  tile->i0 = tx * ts;
  tile->j0 = ty * ts;
  const size_t n = static_cast<size_t>(ts + 1) * (ts + 1);
  tile->z.resize(n);
  tile->flags.resize(n);
  const off_t offset = static_cast<off_t>((static_cast<size_t>(ty) * l.tiles_x + tx) * RecordBytes(ts));
  const auto read_all = [&](void* buf, size_t bytes, off_t at) {
    auto* p = static_cast<char*>(buf);
    while (bytes > 0) {
      const ssize_t got = ::pread(fds_[level], p, bytes, at);
      if (got < 0 && errno == EINTR) continue;
      SELENE_THROW_UNLESS(got > 0, "{}: tile ({}, {}) of level {} cannot be read ({})", dir_.string(), tx, ty, level,
                          got < 0 ? std::strerror(errno) : "end of file");
      p += got;
      at += got;
      bytes -= static_cast<size_t>(got);
    }
  };
  read_all(tile->z.data(), n * sizeof(float), offset);
  read_all(tile->flags.data(), n, offset + static_cast<off_t>(n * sizeof(float)));
  return tile;
}

void TileCache::Insert(uint64_t key, std::shared_ptr<const Tile> tile) {
  const auto bytes = static_cast<int64_t>(tile->bytes());
  // Evict least recently used tiles until the new one fits.
  while (!lru_.empty() && stats_.resident_bytes + bytes > budget_) {
    const uint64_t victim = lru_.back();
    lru_.pop_back();
    auto it = map_.find(victim);
    stats_.resident_bytes -= static_cast<int64_t>(it->second.tile->bytes());
    map_.erase(it);
    ++stats_.evictions;
  }
  lru_.push_front(key);
  map_[key] = {std::move(tile), lru_.begin()};
  stats_.resident_bytes += bytes;
  stats_.peak_resident_bytes = std::max(stats_.peak_resident_bytes, stats_.resident_bytes);
}

std::shared_ptr<const Tile> TileCache::Get(int level, int tx, int ty) {
  if (level < 0 || level >= static_cast<int>(index_.levels.size())) return nullptr;
  const auto& l = index_.levels[level];
  if (tx < 0 || ty < 0 || tx >= l.tiles_x || ty >= l.tiles_y) return nullptr;
  const uint64_t key = Key(level, tx, ty);
  if (auto it = map_.find(key); it != map_.end()) {
    ++stats_.hits;
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return it->second.tile;
  }
  ++stats_.misses;
  auto tile = Load(level, tx, ty);
  Insert(key, tile);
  return tile;
}

void TileCache::Prefetch(double x, double y, double radius_m, int level) {
  if (level < 0 || level >= static_cast<int>(index_.levels.size())) return;
  const auto& l = index_.levels[level];
  const GridGeometry& g = l.geometry;
  const int ts = index_.tile_size;
  const auto tile_x = [&](double wx) { return static_cast<int>(std::floor(g.I(wx) / ts)); };
  const auto tile_y = [&](double wy) { return static_cast<int>(std::floor(g.J(wy) / ts)); };
  const int tx0 = std::max(0, tile_x(x - radius_m)), tx1 = std::min(l.tiles_x - 1, tile_x(x + radius_m));
  const int ty0 = std::max(0, tile_y(y - radius_m)), ty1 = std::min(l.tiles_y - 1, tile_y(y + radius_m));
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      const uint64_t key = Key(level, tx, ty);
      if (auto it = map_.find(key); it != map_.end()) {
        lru_.splice(lru_.begin(), lru_, it->second.lru);
        continue;
      }
      Insert(key, Load(level, tx, ty));
      ++stats_.prefetched;
    }
  }
}

}  // namespace selene::terrain
