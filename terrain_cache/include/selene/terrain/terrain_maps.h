// Map images of a terrain cache: slope (as in LSOS Figure 3) and shaded
// relief. Pixels are the posts of one pyramid level, north up; missing data
// has its own colour (magenta) and never looks like flat ground.
#pragma once

#include <cstdint>
#include <vector>

#include "selene/terrain/terrain_query.h"

namespace selene::terrain {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row 0 at the top
  void Put(int x, int y, uint8_t r, uint8_t g, uint8_t b) {
    const size_t k = (static_cast<size_t>(y) * width + x) * 3;
    rgb[k] = r;
    rgb[k + 1] = g;
    rgb[k + 2] = b;
  }
};

inline constexpr uint8_t kNoDataRgb[3] = {255, 0, 255};

// The finest level whose larger side has at most max_side posts.
int LevelForSide(const CacheIndex& index, int max_side);

// Slope in degrees per post (central differences; missing if a neighbour
// is missing), coloured 0..max_slope_deg, with a legend in degrees on the
// right and a NoData swatch.
RgbImage SlopeMap(TerrainQuery* query, int level, double max_slope_deg);

// Lambertian shading under a sun at azimuth (deg from north, clockwise)
// and elevation (deg), grey; missing data magenta.
RgbImage ShadedRelief(TerrainQuery* query, int level, double sun_azimuth_deg, double sun_elevation_deg);

// Slope of every post of a level in degrees (NaN where missing).
std::vector<float> SlopeDegrees(const HeightGrid& grid);

}  // namespace selene::terrain
