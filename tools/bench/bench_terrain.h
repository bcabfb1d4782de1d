// `selene bench terrain make|import|traverse`: a large-DEM benchmark in
// three processes, so each phase's peak memory is its own.
//   make      writes an uncompressed Float32 GeoTIFF of an analytic surface
//   import    imports it into a terrain cache (streamed), reports MB/s
//   traverse  drives a moving query point across the cache with a byte
//             budget; checks heights against the analytic surface; reports
//             peak RSS, resident query time, tile-miss times (cold and warm
//             page cache)
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

namespace selene::bench {

nlohmann::json BenchTerrainMake(int size, double spacing_m, const std::filesystem::path& out);
nlohmann::json BenchTerrainImport(const std::filesystem::path& dem, const std::filesystem::path& cache);
nlohmann::json BenchTerrainTraverse(const std::filesystem::path& cache, int64_t budget_bytes);

// Peak resident set size of this process (VmHWM), bytes.
int64_t PeakRssBytes();

}  // namespace selene::bench
