#include "cli/terrain_command.h"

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

}  // namespace

std::string TerrainImport(const TerrainImportOptions& o) {
  const terrain::DemInfo info = terrain::ImportDem(o.input, o.out, o.read, o.tile_size);
  const terrain::CacheIndex index = terrain::ReadCacheIndex(o.out);
  const auto& g = index.levels.front().geometry;
  return fmt::format("{} -> {}: {}x{} posts of {:.4g} x {:.4g} m{}, {} levels, {:.2f} % valid, heights {:.3f} .. {:.3f} m",
                     o.input.string(), o.out.string(), g.width, g.height, g.spacing_x, g.spacing_y,
                     info.reprojected ? " (reprojected to a local frame)" : "", index.levels.size(),
                     100.0 * index.valid_fraction, index.min_z, index.max_z);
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
  terrain::RefinedTerrain refined(&q, p);
  const terrain::HeightGrid grid = refined.Window(cx, cy, half_m, half_m, spacing_m);
  terrain::CacheIndex meta;
  meta.crs_wkt = tiles.index().crs_wkt;
  meta.source = fmt::format("{} refined around ({}, {}) at {} m, seed {}{}", cache.string(), cx, cy, spacing_m, seed,
                            detail ? "" : ", detail off");
  meta.synthetic = detail;
  const terrain::CacheIndex index = terrain::WriteCache(grid, meta, out);
  return fmt::format("{}: {}x{} posts of {} m, {:.2f} % valid, heights {:.3f} .. {:.3f} m", out.string(),
                     grid.width(), grid.height(), spacing_m, 100 * index.valid_fraction, index.min_z, index.max_z);
}

std::string TerrainSynth(const TerrainSynthOptions& o) {
  return terrain::WriteSyntheticTerrain(o.params, {o.site_lat_deg, o.site_lon_deg, o.body_radius_m},
                                        {o.geotiff, o.cache, o.tile_size});
}

void TerrainSlopePng(const std::filesystem::path& cache, const std::filesystem::path& png, double max_slope_deg,
                     std::optional<int> level) {
  terrain::TileCache tiles(cache, kMapCacheBudget);
  terrain::TerrainQuery q(&tiles);
  const int l = level.value_or(terrain::LevelForSide(tiles.index(), kMapMaxSide));
  SELENE_THROW_UNLESS(l >= 0 && l < static_cast<int>(tiles.index().levels.size()), "--level {}: the cache has {} levels",
                      l, tiles.index().levels.size());
  const terrain::RgbImage img = terrain::SlopeMap(&q, l, max_slope_deg);
  terrain::WritePng(img.rgb, img.width, img.height, png);
}

void TerrainReliefPng(const std::filesystem::path& cache, const std::filesystem::path& png, double sun_azimuth_deg,
                      double sun_elevation_deg, std::optional<int> level) {
  terrain::TileCache tiles(cache, kMapCacheBudget);
  terrain::TerrainQuery q(&tiles);
  const int l = level.value_or(terrain::LevelForSide(tiles.index(), kMapMaxSide));
  SELENE_THROW_UNLESS(l >= 0 && l < static_cast<int>(tiles.index().levels.size()), "--level {}: the cache has {} levels",
                      l, tiles.index().levels.size());
  const terrain::RgbImage img = terrain::ShadedRelief(&q, l, sun_azimuth_deg, sun_elevation_deg);
  terrain::WritePng(img.rgb, img.width, img.height, png);
}

}  // namespace selene::cli
