#include "cli/terrain_command.h"

#include <algorithm>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "selene/runtime/check.h"
#include "selene/terrain/refined_terrain.h"
#include "selene/terrain/synthetic_cache.h"
#include "selene/terrain/terrain_maps.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"

namespace selene::cli {
namespace {

constexpr int64_t kMapCacheBudget = 512LL << 20;
constexpr int kMapMaxSide = 4096;

nlohmann::json GeometryJson(const terrain::GridGeometry& g) {
  return {{"width", g.width},         {"height", g.height},     {"spacing_x_m", g.spacing_x},
          {"spacing_y_m", g.spacing_y}, {"origin_x_m", g.origin_x}, {"origin_y_m", g.origin_y},
          {"size_x_m", g.size_x()},   {"size_y_m", g.size_y()}};
}

// "wrote FILE: WxH px of level L (S m per pixel), WHAT", and a warning when
// most of the map is missing data (drawn magenta).
std::string MapLine(const std::filesystem::path& png, const terrain::RgbImage& img, const terrain::CacheIndex& index,
                    int level, const std::string& what) {
  const auto& g = index.levels[static_cast<size_t>(level)].geometry;
  std::string line = fmt::format("wrote {}: {}x{} px from level {} (posts {:.4g} m apart), {}", png.string(), img.width,
                                 img.height, level, g.spacing_x, what);
  if (index.valid_fraction < 0.5)
    line += fmt::format("\nwarning: only {:.2f} % of the cache has heights; the rest is drawn magenta",
                        100 * index.valid_fraction);
  return line;
}

}  // namespace

std::string TerrainImport(const TerrainImportOptions& o) {
  const terrain::DemInfo info = terrain::ImportDem(o.input, o.out, o.read, o.tile_size);
  const terrain::CacheIndex index = terrain::ReadCacheIndex(o.out);
  const auto& g = index.levels.front().geometry;
  std::string out = fmt::format(
      "{} -> {}: {}x{} posts of {:.4g} x {:.4g} m{}, {} levels, {:.2f} % valid, heights {:.3f} .. {:.3f} m",
      o.input.string(), o.out.string(), g.width, g.height, g.spacing_x, g.spacing_y,
      info.reprojected ? " (reprojected to a local frame)" : "", index.levels.size(), 100.0 * index.valid_fraction,
      index.min_z, index.max_z);
  // a projected DEM keeps its own grid: the geographic cut-out options do nothing
  const bool cut = o.read.center_lat_deg || o.read.half_extent_m || o.read.spacing_m;
  if (!info.reprojected && cut)
    out += fmt::format("\nwarning: {} is in a projected CRS and keeps its own grid, so --center, --half-extent and "
                       "--spacing were ignored (they cut out and resample geographic DEMs; add --local-frame to "
                       "reproject a projected one)",
                       o.input.string());
  if (index.valid_fraction < 0.5)
    out += fmt::format("\nwarning: only {:.2f} % of the cache has heights (the rest is the DEM's missing data); "
                       "--fill-nodata fills holes",
                       100.0 * index.valid_fraction);
  return out;
}

std::string TerrainInfo(const std::filesystem::path& path) {
  nlohmann::json j;
  if (std::filesystem::is_directory(path)) {
    const terrain::CacheIndex index = terrain::ReadCacheIndex(path);
    j = {{"kind", "cache"},
         {"source", index.source},
         {"tile_size", index.tile_size},
         {"valid_fraction", index.valid_fraction},
         {"min_z_m", index.min_z},
         {"max_z_m", index.max_z},
         {"filled", index.filled},
         {"synthetic", index.synthetic},
         {"ground_width_m", index.ground_width_m},
         {"ground_height_m", index.ground_height_m},
         {"levels", nlohmann::json::array()}};
    for (const auto& l : index.levels)
      j["levels"].push_back({{"geometry", GeometryJson(l.geometry)}, {"tiles_x", l.tiles_x}, {"tiles_y", l.tiles_y}});
  } else {
    const terrain::Dem dem = terrain::ReadDemNative(path);
    const auto& i = dem.info;
    j = {{"kind", "dem"},
         {"path", i.path},
         {"driver", i.driver},
         {"width", i.source_width},
         {"height", i.source_height},
         {"scale", i.scale},
         {"offset", i.offset},
         {"nodata", i.nodata ? nlohmann::json(*i.nodata) : nlohmann::json(nullptr)},
         {"valid_fraction", i.valid_fraction},
         {"min_z_m", i.min_z},
         {"max_z_m", i.max_z},
         {"has_crs", !i.source_crs_wkt.empty()}};
    if (!i.source_crs_wkt.empty()) {
      // footprint on the body, through the import path
      try {
        terrain::DemReadOptions probe;
        const terrain::Dem placed = terrain::ReadDem(path, probe);
        j["ground_width_m"] = placed.info.ground_width_m;
        j["ground_height_m"] = placed.info.ground_height_m;
        j["center_lat_deg"] = placed.info.center_lat_deg;
        j["center_lon_deg"] = placed.info.center_lon_deg;
        j["body_radius_m"] = placed.info.body_radius_m;
      } catch (const Error& e) {
        j["placement_error"] = e.what();
      }
    }
  }
  return j.dump(2);
}

std::string TerrainRefine(const std::filesystem::path& cache, double cx, double cy, double half_m, double spacing_m,
                          uint64_t seed, bool detail, const std::filesystem::path& out) {
  terrain::TileCache tiles(cache, kMapCacheBudget);
  terrain::TerrainQuery q(&tiles);
  terrain::RefinementParams p;
  p.seed = seed;
  p.enabled = detail;
  // the window must overlap the cache's heights: a window elsewhere would
  // write a cache with nothing in it
  const terrain::GridGeometry& g = tiles.index().levels.front().geometry;
  const double x0 = g.origin_x, x1 = g.origin_x + g.size_x(), y0 = g.origin_y, y1 = g.origin_y + g.size_y();
  const double lo_x = std::min(x0, x1), hi_x = std::max(x0, x1), lo_y = std::min(y0, y1), hi_y = std::max(y0, y1);
  SELENE_THROW_UNLESS(cx + half_m > lo_x && cx - half_m < hi_x && cy + half_m > lo_y && cy - half_m < hi_y,
                      "--center {},{} --half {}: the window is outside {}, which covers x {:.1f} .. {:.1f} m and y "
                      "{:.1f} .. {:.1f} m of its frame (`selene terrain info {}`); --center is X,Y in that frame",
                      cx, cy, half_m, cache.string(), lo_x, hi_x, lo_y, hi_y, cache.string());
  terrain::RefinedTerrain refined(&q, p);
  const terrain::HeightGrid grid = refined.Window(cx, cy, half_m, half_m, spacing_m);
  SELENE_THROW_UNLESS(grid.ValidFraction() > 0,
                      "--center {},{} --half {}: no heights of {} in the window (all missing data); nothing written",
                      cx, cy, half_m, cache.string());
  terrain::CacheIndex meta;
  meta.crs_wkt = tiles.index().crs_wkt;
  meta.source = fmt::format("{} refined around ({}, {}) at {} m, seed {}{}", cache.string(), cx, cy, spacing_m, seed,
                            detail ? "" : ", detail off");
  meta.synthetic = detail;
  const terrain::CacheIndex index = terrain::WriteCache(grid, meta, out);
  std::string msg = fmt::format("{}: {}x{} posts of {} m, {:.2f} % valid, heights {:.3f} .. {:.3f} m", out.string(),
                                grid.width(), grid.height(), spacing_m, 100 * index.valid_fraction, index.min_z,
                                index.max_z);
  if (index.valid_fraction < 0.5)
    msg += fmt::format("\nwarning: only {:.2f} % of the window has heights: it reaches past {}'s data",
                       100 * index.valid_fraction, cache.string());
  return msg;
}

std::string TerrainSynth(const TerrainSynthOptions& o) {
  return terrain::WriteSyntheticTerrain(o.params, {o.site_lat_deg, o.site_lon_deg, o.body_radius_m},
                                        {o.geotiff, o.cache, o.tile_size});
}

std::string TerrainSlopePng(const std::filesystem::path& cache, const std::filesystem::path& png, double max_slope_deg,
                            std::optional<int> level) {
  terrain::TileCache tiles(cache, kMapCacheBudget);
  terrain::TerrainQuery q(&tiles);
  const int l = level.value_or(terrain::LevelForSide(tiles.index(), kMapMaxSide));
  SELENE_THROW_UNLESS(l >= 0 && l < static_cast<int>(tiles.index().levels.size()), "--level {}: the cache has {} levels",
                      l, tiles.index().levels.size());
  const terrain::RgbImage img = terrain::SlopeMap(&q, l, max_slope_deg);
  terrain::WritePng(img.rgb, img.width, img.height, png);
  return MapLine(png, img, tiles.index(), l, fmt::format("slope 0 .. {} deg", max_slope_deg));
}

std::string TerrainReliefPng(const std::filesystem::path& cache, const std::filesystem::path& png,
                             double sun_azimuth_deg, double sun_elevation_deg, std::optional<int> level) {
  terrain::TileCache tiles(cache, kMapCacheBudget);
  terrain::TerrainQuery q(&tiles);
  const int l = level.value_or(terrain::LevelForSide(tiles.index(), kMapMaxSide));
  SELENE_THROW_UNLESS(l >= 0 && l < static_cast<int>(tiles.index().levels.size()), "--level {}: the cache has {} levels",
                      l, tiles.index().levels.size());
  const terrain::RgbImage img = terrain::ShadedRelief(&q, l, sun_azimuth_deg, sun_elevation_deg);
  terrain::WritePng(img.rgb, img.width, img.height, png);
  return MapLine(png, img, tiles.index(), l,
                 fmt::format("Sun at azimuth {} deg, elevation {} deg", sun_azimuth_deg, sun_elevation_deg));
}

}  // namespace selene::cli
