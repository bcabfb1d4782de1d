// `selene terrain ...`: import a DEM into a cache, describe a cache or DEM,
// draw slope and shaded-relief maps.
#pragma once

#include <filesystem>
#include <optional>
#include <cstdint>
#include <string>

#include "selene/terrain/dem.h"
#include "selene/terrain/synthetic.h"

namespace selene::cli {

struct TerrainImportOptions {
  std::filesystem::path input;
  std::filesystem::path out;
  terrain::DemReadOptions read;
  int tile_size = 256;
};

struct TerrainSynthOptions {
  terrain::SyntheticParams params;
  double site_lat_deg = 0.0, site_lon_deg = 0.0;  // where the local frame sits on the Moon
  double body_radius_m = 1737400.0;              // the local frame's sphere (IAU Moon 2000 by default)
  std::filesystem::path geotiff;                 // empty: none
  std::filesystem::path cache;                   // empty: none
  int tile_size = 256;
};

// Returns a one-paragraph summary of what was written.
std::string TerrainImport(const TerrainImportOptions& options);
// Describes a cache directory or a DEM file as JSON text.
std::string TerrainInfo(const std::filesystem::path& cache_or_dem);
// Refines a window of a cache (detail on demand) into a new cache.
std::string TerrainRefine(const std::filesystem::path& cache, double cx, double cy, double half_m, double spacing_m,
                          uint64_t seed, bool detail, const std::filesystem::path& out);
struct TerrainSynthOptions;
// Generates synthetic terrain; writes a GeoTIFF and/or a cache, and the
// crater and rock lists as CSV beside them.
std::string TerrainSynth(const TerrainSynthOptions& options);

std::string TerrainSlopePng(const std::filesystem::path& cache, const std::filesystem::path& png, double max_slope_deg,
                     std::optional<int> level);
std::string TerrainReliefPng(const std::filesystem::path& cache, const std::filesystem::path& png, double sun_azimuth_deg,
                      double sun_elevation_deg, std::optional<int> level);

}  // namespace selene::cli
