// The tiled, multi-resolution on-disk terrain cache and its bounded
// in-memory LRU.
//
// On disk, a cache is a directory: index.json (geometry, CRS, levels,
// provenance) and one level_N.bin per pyramid level. Level 0 holds the
// posts at full resolution; level n+1 has every other post of level n
// (spacing x2), smoothed with a 3x3 tent over the valid posts; a coarse
// post is valid only where the fine post under it is. Each level is cut into
// tiles of T x T cells stored as (T+1) x (T+1) posts -- neighbouring tiles
// share their border posts, so any bilinear cell lies inside one tile. A
// tile record is (T+1)^2 float32 heights (NaN where missing) followed by
// (T+1)^2 flag bytes (PostFlag), tiles in row-major order (tx fastest).
//
// In memory, TileCache reads tiles with pread into an LRU bounded by a byte
// budget; a resident tile is never read twice, and Prefetch loads the tiles
// around a point before they are needed. TileCache is not thread-safe: one
// owner thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <list>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "selene/terrain/height_grid.h"

namespace selene::terrain {

struct CacheLevel {
  GridGeometry geometry;  // posts of this level
  int tiles_x = 0, tiles_y = 0;
};

struct CacheIndex {
  int tile_size = 256;  // cells per tile side
  std::vector<CacheLevel> levels;
  std::string crs_wkt;
  std::string source;        // what the cache was made from
  double valid_fraction = 0;  // of level 0
  double min_z = 0, max_z = 0;
  bool filled = false;        // holes were filled (kFilled posts exist)
  bool synthetic = false;     // some heights are procedural (kSynthetic)
  double ground_width_m = 0, ground_height_m = 0;  // true size on the body, when known
};

struct Tile {
  int level = 0, tx = 0, ty = 0;
  int posts = 0;          // tile_size + 1
  int i0 = 0, j0 = 0;     // level post index of the tile's post (0, 0)
  std::vector<float> z;
  std::vector<uint8_t> flags;
  size_t bytes() const { return z.size() * sizeof(float) + flags.size(); }
};

// Bytes of one tile record ((T+1)^2 heights and flags).
size_t TileRecordBytes(int tile_size);

// Bytes of the level files a cache of this level-0 grid takes on disk, all
// levels (a double: a raster of 10^6 x 10^6 posts needs terabytes, and the
// figure is for comparing with free space and for messages).
double CacheFileBytes(const GridGeometry& level0, int tile_size);

// Writes a cache window by window, so that a DEM larger than memory can be
// imported: level 0 arrives one row of tiles at a time (south to north),
// each row whole or as blocks of tile columns (west to east), then Finish
// builds the coarser levels from the files and writes the index. Memory:
// one window, then a tile cache bounded by memory_budget_bytes (the coarser
// levels are built a block of tile columns at a time when a whole row of
// tiles would not fit it).
class CacheWriter {
 public:
  // Creates dir (an existing cache there is replaced).
  CacheWriter(const std::filesystem::path& dir, const GridGeometry& level0, int tile_size = 256,
              int64_t memory_budget_bytes = std::numeric_limits<int64_t>::max());
  ~CacheWriter();
  CacheWriter(const CacheWriter&) = delete;
  CacheWriter& operator=(const CacheWriter&) = delete;

  int tile_size() const { return tile_size_; }
  int tile_rows() const;
  int tile_columns() const;
  int64_t valid_posts() const { return valid_; }
  // Level-0 posts of tile row ty: j in [ty * T, min(ty * T + T, height - 1)],
  // all i; strip(i, j - ty * T). Rows must come in order ty = 0, 1, ...
  void AddTileRow(int ty, const HeightGrid& strip);
  // Tiles tx0 .. tx0 + tiles - 1 of tile row ty: posts i in [tx0 * T,
  // min((tx0 + tiles) * T, width - 1)] and the rows AddTileRow takes;
  // window(i - tx0 * T, j - ty * T). Tiles must come in file order (tx
  // fastest), each once.
  void AddTiles(int ty, int tx0, int tiles, const HeightGrid& window);
  // Builds the pyramid and writes index.json (last, so a cache is
  // complete when it has one). Valid fraction and height range are
  // counted from the posts written.
  CacheIndex Finish(const CacheIndex& metadata);

 private:
  std::filesystem::path dir_;
  GridGeometry level0_;
  int tile_size_;
  int64_t budget_;
  int next_row_ = 0, next_col_ = 0;
  int fd_ = -1;
  int64_t valid_ = 0;
  double min_z_, max_z_;
};

// Cuts a grid into a cache at dir (created; an existing cache there is
// replaced). Levels are added down to one tile, or until a side would fall
// below two posts. memory_budget_bytes bounds the tile cache the coarser
// levels are built through (the grid itself comes on top).
CacheIndex WriteCache(const HeightGrid& grid, const CacheIndex& metadata, const std::filesystem::path& dir,
                      int tile_size = 256, int64_t memory_budget_bytes = std::numeric_limits<int64_t>::max());

// Reads index.json; throws selene::Error naming the file and the problem.
CacheIndex ReadCacheIndex(const std::filesystem::path& dir);

// Removes a cache's own files (level_*.bin, index.json*) from dir and
// nothing else.
void RemoveCacheFiles(const std::filesystem::path& dir);

struct TileCacheStats {
  int64_t hits = 0;
  int64_t misses = 0;      // Get calls that had to read the tile
  int64_t prefetched = 0;  // tiles read by Prefetch
  int64_t evictions = 0;
  int64_t resident_bytes = 0;
  int64_t peak_resident_bytes = 0;
};

class TileCache {
 public:
  // Throws selene::Error if the cache is missing or inconsistent.
  TileCache(const std::filesystem::path& dir, int64_t budget_bytes);
  // Over the levels an index names, before index.json exists (the cache
  // writer reads back the levels it has written).
  TileCache(const std::filesystem::path& dir, const CacheIndex& index, int64_t budget_bytes);
  ~TileCache();
  TileCache(const TileCache&) = delete;
  TileCache& operator=(const TileCache&) = delete;

  const CacheIndex& index() const { return index_; }
  const std::filesystem::path& dir() const { return dir_; }
  const TileCacheStats& stats() const { return stats_; }
  int64_t budget_bytes() const { return budget_; }

  // The tile, read from disk if not resident. Null outside the level.
  std::shared_ptr<const Tile> Get(int level, int tx, int ty);
  // Loads the tiles of a level within radius_m of (x, y) that are not
  // resident, nearest first, and no more than the budget holds: it never
  // evicts a tile it loaded (or touched) in the same call.
  void Prefetch(double x, double y, double radius_m, int level = 0);
  bool Resident(int level, int tx, int ty) const;

 private:
  struct Entry {
    std::shared_ptr<const Tile> tile;
    std::list<uint64_t>::iterator lru;
  };
  static uint64_t Key(int level, int tx, int ty) {
    return (static_cast<uint64_t>(level) << 48) | (static_cast<uint64_t>(ty) << 24) | static_cast<uint64_t>(tx);
  }
  std::shared_ptr<const Tile> Load(int level, int tx, int ty);
  void Insert(uint64_t key, std::shared_ptr<const Tile> tile);

  std::filesystem::path dir_;
  CacheIndex index_;
  int64_t budget_;
  std::vector<int> fds_;  // one per level
  std::unordered_map<uint64_t, Entry> map_;
  std::list<uint64_t> lru_;  // front: most recent
  std::vector<std::pair<double, uint64_t>> prefetch_order_;  // scratch, reused
  TileCacheStats stats_;
};

}  // namespace selene::terrain
