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

int TilesFor(int posts, int tile_size) {
  return std::max(1, static_cast<int>((static_cast<int64_t>(posts) - 1 + tile_size - 1) / tile_size));
}

std::string LevelFile(int level) { return "level_" + std::to_string(level) + ".bin"; }

nlohmann::json GeometryJson(const GridGeometry& g) {
  return {{"width", g.width},         {"height", g.height},     {"spacing_x", g.spacing_x},
          {"spacing_y", g.spacing_y}, {"origin_x", g.origin_x}, {"origin_y", g.origin_y}};
}

void WriteIndex(const CacheIndex& index, const std::filesystem::path& dir) {
  nlohmann::json j = {{"format", kFormat},
                      {"version", kVersion},
                      {"tile_size", index.tile_size},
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
  // write then rename, so a reader never sees half an index
  const auto tmp = dir / "index.json.tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: cannot write the cache index", tmp.string());
  }
  std::filesystem::rename(tmp, dir / "index.json");
}

int OpenForWrite(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  SELENE_THROW_UNLESS(fd >= 0, "{}: cannot create the cache file ({})", file.string(), std::strerror(errno));
  return fd;
}

void WriteAll(int fd, const void* data, size_t bytes, const std::string& what) {
  const auto* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::write(fd, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    SELENE_THROW_UNLESS(n > 0, "{}: write failed ({})", what, n < 0 ? std::strerror(errno) : "no progress");
    p += n;
    bytes -= static_cast<size_t>(n);
  }
}

// WriteAll at a file offset, for tiles written out of file order.
void WriteAllAt(int fd, const void* data, size_t bytes, off_t at, const std::string& what) {
  const auto* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::pwrite(fd, p, bytes, at);
    if (n < 0 && errno == EINTR) continue;
    SELENE_THROW_UNLESS(n > 0, "{}: write failed ({})", what, n < 0 ? std::strerror(errno) : "no progress");
    p += n;
    at += n;
    bytes -= static_cast<size_t>(n);
  }
}

// One tile record from a post accessor post(i, j, &z, &flags) over level
// post indices; posts outside the level are missing.
template <typename PostFn>
void FillTile(int tile_size, int tx, int ty, const GridGeometry& g, PostFn&& post, std::vector<float>* z,
              std::vector<uint8_t>* flags) {
  const int n = tile_size + 1;
  for (int b = 0; b < n; ++b) {
    for (int a = 0; a < n; ++a) {
      const int i = tx * tile_size + a, j = ty * tile_size + b;
      const size_t k = static_cast<size_t>(b) * n + a;
      float zz = std::numeric_limits<float>::quiet_NaN();
      uint8_t ff = 0;
      if (i < g.width && j < g.height) post(i, j, &zz, &ff);
      if (!(ff & kValid)) {
        zz = std::numeric_limits<float>::quiet_NaN();
        ff = 0;
      }
      (*z)[k] = zz;
      (*flags)[k] = ff;
    }
  }
}

CacheLevel LevelFor(const GridGeometry& g, int tile_size) {
  return {g, TilesFor(g.width, tile_size), TilesFor(g.height, tile_size)};
}

// Every other post of g, at twice the spacing.
GridGeometry Coarser(const GridGeometry& f) {
  GridGeometry c = f;
  c.width = (f.width - 1) / 2 + 1;
  c.height = (f.height - 1) / 2 + 1;
  c.spacing_x *= 2;
  c.spacing_y *= 2;
  return c;
}

// Levels go down to one tile, but never to a side of one post (a level
// needs 2x2 posts): a raster far wider than tall stops early.
bool HasCoarserLevel(const CacheLevel& l) {
  return (l.tiles_x > 1 || l.tiles_y > 1) && l.geometry.width >= 3 && l.geometry.height >= 3;
}

// Level n+1 from level n, read back through a bounded TileCache: every
// other post, a 3x3 tent over the valid posts; valid only where the post
// under it is valid, so holes stay holes.
void WriteCoarserLevel(const std::filesystem::path& dir, CacheIndex* index, int64_t memory_budget_bytes) {
  static constexpr double kW[3] = {0.25, 0.5, 0.25};
  const int level = static_cast<int>(index->levels.size()) - 1;
  const GridGeometry f = index->levels.back().geometry;
  const GridGeometry c = Coarser(f);
  const CacheLevel out = LevelFor(c, index->tile_size);

  const int ts = index->tile_size;
  const auto rec = static_cast<int64_t>(RecordBytes(ts));
  // Output tiles are swept south to north over a block of tile columns;
  // output tile tx reads fine tile columns 2 tx - 1 .. 2 tx + 2 and four
  // fine rows, the next row of output tiles two of the same rows. Five rows
  // of the block's fine tiles resident means no fine tile is read twice
  // but those on a block's edge. The block is the whole width when that
  // fits the budget (less the record being written), else as wide as fits:
  // a wide raster's coarser levels must not hold rows of tiles that grow
  // with its width.
  const int64_t room = std::max<int64_t>(rec, memory_budget_bytes - rec);
  const auto resident = [&](int64_t block) { return 5 * (2 * block + 4) * rec; };
  const int block = static_cast<int>(std::clamp<int64_t>((room / (5 * rec) - 4) / 2, 1, out.tiles_x));
  const int64_t lru = std::clamp<int64_t>(std::max<int64_t>(32LL << 20, resident(block)), rec, room);
  TileCache fine(dir, *index, lru);  // index.json comes last, when all levels exist
  std::shared_ptr<const Tile> memo;
  const auto fine_post = [&](int i, int j, float* z, uint8_t* flags) {
    const int tx = std::min(i, std::max(0, f.width - 2)) / ts, ty = std::min(j, std::max(0, f.height - 2)) / ts;
    if (!memo || memo->tx != tx || memo->ty != ty) memo = fine.Get(level, tx, ty);
    const size_t k = static_cast<size_t>(j - memo->j0) * memo->posts + (i - memo->i0);
    *z = memo->z[k];
    *flags = memo->flags[k];
  };
  const auto coarse_post = [&](int i, int j, float* z, uint8_t* flags) {
    float zc;
    uint8_t fc;
    fine_post(2 * i, 2 * j, &zc, &fc);
    if (!(fc & kValid)) return;
    double sum = 0, wsum = 0;
    uint8_t acc = kValid;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int x = 2 * i + di, y = 2 * j + dj;
        if (x < 0 || y < 0 || x >= f.width || y >= f.height) continue;
        float zz;
        uint8_t ff;
        fine_post(x, y, &zz, &ff);
        if (!(ff & kValid)) continue;
        const double w = kW[di + 1] * kW[dj + 1];
        sum += w * zz;
        wsum += w;
        acc |= ff & (kFilled | kSynthetic);
      }
    }
    *z = static_cast<float>(sum / wsum);
    *flags = acc;
  };
  const auto file = dir / LevelFile(level + 1);
  const int fd = OpenForWrite(file);
  std::vector<float> zbuf(static_cast<size_t>(ts + 1) * (ts + 1));
  std::vector<uint8_t> fbuf(zbuf.size());
  try {
    for (int tx0 = 0; tx0 < out.tiles_x; tx0 += block) {
      for (int ty = 0; ty < out.tiles_y; ++ty) {
        for (int tx = tx0; tx < std::min(out.tiles_x, tx0 + block); ++tx) {
          FillTile(ts, tx, ty, c, coarse_post, &zbuf, &fbuf);
          const auto at = static_cast<off_t>((static_cast<int64_t>(ty) * out.tiles_x + tx) * rec);
          WriteAllAt(fd, zbuf.data(), zbuf.size() * sizeof(float), at, file.string());
          WriteAllAt(fd, fbuf.data(), fbuf.size(), at + static_cast<off_t>(zbuf.size() * sizeof(float)),
                     file.string());
        }
      }
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  index->levels.push_back(out);
}

}  // namespace

size_t TileRecordBytes(int tile_size) { return RecordBytes(tile_size); }

double CacheFileBytes(const GridGeometry& level0, int tile_size) {
  const auto rec = static_cast<double>(RecordBytes(tile_size));
  CacheLevel l = LevelFor(level0, tile_size);
  double bytes = static_cast<double>(l.tiles_x) * l.tiles_y * rec;
  while (HasCoarserLevel(l)) {
    l = LevelFor(Coarser(l.geometry), tile_size);
    bytes += static_cast<double>(l.tiles_x) * l.tiles_y * rec;
  }
  return bytes;
}

CacheWriter::CacheWriter(const std::filesystem::path& dir, const GridGeometry& level0, int tile_size,
                         int64_t memory_budget_bytes)
    : dir_(dir), level0_(level0), tile_size_(tile_size), budget_(memory_budget_bytes), min_z_(INFINITY),
      max_z_(-INFINITY) {
  SELENE_THROW_UNLESS(tile_size >= 8 && tile_size <= 4096, "tile size {} out of range 8..4096", tile_size);
  SELENE_THROW_UNLESS(level0.width >= 2 && level0.height >= 2, "a terrain cache needs at least 2x2 posts");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  SELENE_THROW_UNLESS(!ec, "{}: cannot create the cache directory ({})", dir.string(), ec.message());
  RemoveCacheFiles(dir);
  fd_ = OpenForWrite(dir / LevelFile(0));
}

CacheWriter::~CacheWriter() {
  if (fd_ >= 0) ::close(fd_);
}

int CacheWriter::tile_rows() const { return TilesFor(level0_.height, tile_size_); }

int CacheWriter::tile_columns() const { return TilesFor(level0_.width, tile_size_); }

void CacheWriter::AddTileRow(int ty, const HeightGrid& strip) {
  SELENE_DEMAND(strip.width() == level0_.width);
  AddTiles(ty, 0, tile_columns(), strip);
}

void CacheWriter::AddTiles(int ty, int tx0, int tiles, const HeightGrid& window) {
  SELENE_DEMAND_MSG(ty == next_row_ && tx0 == next_col_, "tiles from ({}, {}) added out of order (expected ({}, {}))",
                    tx0, ty, next_col_, next_row_);
  const int tx1 = tx0 + tiles;
  SELENE_DEMAND(tiles >= 1 && tx1 <= tile_columns());
  const int i0 = tx0 * tile_size_, j0 = ty * tile_size_;
  const int rows = std::min(tile_size_, level0_.height - 1 - j0) + 1;
  const int cols =
      static_cast<int>(std::min<int64_t>(static_cast<int64_t>(tiles) * tile_size_, level0_.width - 1 - i0)) + 1;
  SELENE_DEMAND(window.width() >= cols && window.height() >= rows);
  std::vector<float> zbuf(static_cast<size_t>(tile_size_ + 1) * (tile_size_ + 1));
  std::vector<uint8_t> fbuf(zbuf.size());
  const auto post = [&](int i, int j, float* z, uint8_t* flags) {
    *z = window.z(i - i0, j - j0);
    *flags = window.flags(i - i0, j - j0);
  };
  const std::string what = (dir_ / LevelFile(0)).string();
  for (int tx = tx0; tx < tx1; ++tx) {
    FillTile(tile_size_, tx, ty, level0_, post, &zbuf, &fbuf);
    WriteAll(fd_, zbuf.data(), zbuf.size() * sizeof(float), what);
    WriteAll(fd_, fbuf.data(), fbuf.size(), what);
  }
  // statistics over the posts this window owns (its top row is the next
  // row's bottom, its east column the next block's west)
  const bool last_row = ty + 1 == tile_rows(), last_col = tx1 == tile_columns();
  const int own_rows = last_row ? rows : rows - 1, own_cols = last_col ? cols : cols - 1;
  for (int j = 0; j < own_rows; ++j) {
    for (int i = 0; i < own_cols; ++i) {
      if (!window.valid(i, j)) continue;
      ++valid_;
      min_z_ = std::min<double>(min_z_, window.z(i, j));
      max_z_ = std::max<double>(max_z_, window.z(i, j));
    }
  }
  next_col_ = last_col ? 0 : tx1;
  next_row_ += last_col ? 1 : 0;
}

CacheIndex CacheWriter::Finish(const CacheIndex& metadata) {
  SELENE_DEMAND_MSG(next_row_ == tile_rows() && next_col_ == 0, "cache finished after {} of {} tile rows", next_row_,
                    tile_rows());
  ::close(fd_);
  fd_ = -1;
  CacheIndex index = metadata;
  index.tile_size = tile_size_;
  index.levels = {LevelFor(level0_, tile_size_)};
  index.valid_fraction = static_cast<double>(valid_) / (static_cast<double>(level0_.width) * level0_.height);
  if (valid_ > 0) {
    index.min_z = min_z_;
    index.max_z = max_z_;
  }
  while (HasCoarserLevel(index.levels.back())) WriteCoarserLevel(dir_, &index, budget_);
  WriteIndex(index, dir_);
  return index;
}

CacheIndex WriteCache(const HeightGrid& grid, const CacheIndex& metadata, const std::filesystem::path& dir,
                      int tile_size, int64_t memory_budget_bytes) {
  CacheWriter writer(dir, grid.geometry(), tile_size, memory_budget_bytes);
  for (int ty = 0; ty < writer.tile_rows(); ++ty) {
    const int j0 = ty * tile_size;
    GridGeometry sg = grid.geometry();
    sg.height = std::min(tile_size, grid.height() - 1 - j0) + 1;
    sg.origin_y = grid.geometry().Y(j0);
    HeightGrid strip(sg);
    std::copy_n(grid.data() + grid.Index(0, j0), strip.size(), strip.data());
    std::copy_n(grid.flags_data() + grid.Index(0, j0), strip.size(), strip.flags_data());
    writer.AddTileRow(ty, strip);
  }
  return writer.Finish(metadata);
}

void RemoveCacheFiles(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if ((name.rfind("level_", 0) == 0 && e.path().extension() == ".bin") || name.rfind("index.json", 0) == 0)
      std::filesystem::remove(e.path());
  }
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
    SELENE_THROW_UNLESS(index.tile_size >= 8 && index.tile_size <= 4096, "{}: tile_size {} is out of range 8..4096",
                        file.string(), index.tile_size);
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
      const GridGeometry& lg = level.geometry;
      SELENE_THROW_UNLESS(lg.width >= 2 && lg.height >= 2 && lg.width <= (1 << 24) && lg.height <= (1 << 24) &&
                              std::isfinite(lg.spacing_x) && lg.spacing_x > 0 && std::isfinite(lg.spacing_y) &&
                              lg.spacing_y > 0 && std::isfinite(lg.origin_x) && std::isfinite(lg.origin_y),
                          "{}: level {} has an invalid geometry ({}x{} posts, spacing {} x {})", file.string(),
                          index.levels.size(), lg.width, lg.height, lg.spacing_x, lg.spacing_y);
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
    : TileCache(dir, ReadCacheIndex(dir), budget_bytes) {}

TileCache::TileCache(const std::filesystem::path& dir, const CacheIndex& index, int64_t budget_bytes)
    : dir_(dir), index_(index), budget_(budget_bytes) {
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
  const auto tile_x = [&](double wx) { return static_cast<int>(std::floor(std::clamp(g.I(wx) / ts, -1.0, 1e7))); };
  const auto tile_y = [&](double wy) { return static_cast<int>(std::floor(std::clamp(g.J(wy) / ts, -1.0, 1e7))); };
  const int tx0 = std::max(0, tile_x(x - radius_m)), tx1 = std::min(l.tiles_x - 1, tile_x(x + radius_m));
  const int ty0 = std::max(0, tile_y(y - radius_m)), ty1 = std::min(l.tiles_y - 1, tile_y(y + radius_m));
  if (tx0 > tx1 || ty0 > ty1) return;
  // nearest tiles first, by the distance from the point to the tile's centre
  std::vector<std::pair<double, uint64_t>>& order = prefetch_order_;
  order.clear();
  const double tile_w = ts * g.spacing_x, tile_h = ts * g.spacing_y;
  for (int ty = ty0; ty <= ty1; ++ty)
    for (int tx = tx0; tx <= tx1; ++tx)
      order.emplace_back(std::hypot(g.X(tx * ts) + 0.5 * tile_w - x, g.Y(ty * ts) + 0.5 * tile_h - y),
                         Key(level, tx, ty));
  std::sort(order.begin(), order.end());
  // Every tile touched here moves to the front of the LRU; once the budget
  // is full of them, loading more would evict this call's own tiles.
  const auto capacity = static_cast<size_t>(budget_ / static_cast<int64_t>(RecordBytes(ts)));
  size_t touched = 0;
  for (const auto& [dist, key] : order) {
    if (touched >= capacity) break;
    ++touched;
    if (auto it = map_.find(key); it != map_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      continue;
    }
    const int tx = static_cast<int>(key & 0xffffff), ty = static_cast<int>((key >> 24) & 0xffffff);
    Insert(key, Load(level, tx, ty));
    ++stats_.prefetched;
  }
}

}  // namespace selene::terrain
