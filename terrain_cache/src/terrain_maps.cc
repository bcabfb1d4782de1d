#include "selene/terrain/terrain_maps.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "selene/runtime/check.h"

namespace selene::terrain {
namespace {

constexpr double kRad = 180.0 / std::numbers::pi;
constexpr int kMinMapSide = 512;

// A 3x5 bitmap font for legend labels (rows top to bottom, 3 bits each).
const std::array<std::array<uint8_t, 5>, 13>& Glyphs() {
  static const std::array<std::array<uint8_t, 5>, 13> g = {{
      {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
      {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 2, 2, 2}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
      {5, 7, 7, 7, 5},  // N
      {6, 5, 5, 5, 6},  // D
      {2, 5, 2, 0, 0},  // degree sign
  }};
  return g;
}

int GlyphIndex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c == 'N') return 10;
  if (c == 'D') return 11;
  if (c == 'o') return 12;
  return -1;
}

void DrawText(RgbImage* img, int x, int y, const std::string& text, int scale) {
  for (char c : text) {
    const int gi = GlyphIndex(c);
    if (gi >= 0) {
      for (int r = 0; r < 5; ++r)
        for (int col = 0; col < 3; ++col)
          if (Glyphs()[gi][r] & (4 >> col))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx) {
                const int px = x + col * scale + dx, py = y + r * scale + dy;
                if (px >= 0 && py >= 0 && px < img->width && py < img->height) img->Put(px, py, 0, 0, 0);
              }
    }
    x += 4 * scale;
  }
}

// Blue -> cyan -> green -> yellow -> red over [0, 1].
void Ramp(double t, uint8_t out[3]) {
  static const double kStops[5][3] = {{20, 40, 160}, {0, 170, 200}, {40, 180, 60}, {240, 220, 40}, {200, 30, 30}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(3, static_cast<int>(t));
  const double f = t - k;
  for (int c = 0; c < 3; ++c) out[c] = static_cast<uint8_t>(std::lround(kStops[k][c] * (1 - f) + kStops[k + 1][c] * f));
}

HeightGrid WholeLevel(TerrainQuery* q, int level) {
  const GridGeometry& g = q->cache().index().levels.at(level).geometry;
  const double cx = g.X(0.5 * (g.width - 1)), cy = g.Y(0.5 * (g.height - 1));
  return q->Window(cx, cy, 0.5 * g.size_x(), 0.5 * g.size_y(), level);
}

}  // namespace

int LevelForSide(const CacheIndex& index, int max_side) {
  for (size_t l = 0; l < index.levels.size(); ++l) {
    const auto& g = index.levels[l].geometry;
    if (std::max(g.width, g.height) <= max_side) return static_cast<int>(l);
  }
  return static_cast<int>(index.levels.size()) - 1;
}

std::vector<float> SlopeDegrees(const HeightGrid& grid) {
  const int w = grid.width(), h = grid.height();
  const GridGeometry& g = grid.geometry();
  std::vector<float> out(grid.size(), std::numeric_limits<float>::quiet_NaN());
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      // central differences, one-sided at the borders
      const int il = std::max(0, i - 1), ir = std::min(w - 1, i + 1);
      const int jd = std::max(0, j - 1), ju = std::min(h - 1, j + 1);
      if (!grid.valid(i, j) || !grid.valid(il, j) || !grid.valid(ir, j) || !grid.valid(i, jd) || !grid.valid(i, ju))
        continue;
      const double dzdx = (grid.z(ir, j) - grid.z(il, j)) / ((ir - il) * g.spacing_x);
      const double dzdy = (grid.z(i, ju) - grid.z(i, jd)) / ((ju - jd) * g.spacing_y);
      out[grid.Index(i, j)] = static_cast<float>(std::atan(std::hypot(dzdx, dzdy)) * kRad);
    }
  }
  return out;
}

RgbImage SlopeMap(TerrainQuery* q, int level, double max_slope_deg) {
  SELENE_THROW_UNLESS(max_slope_deg > 0 && max_slope_deg <= 90, "maximum slope {} deg out of range (0, 90]",
                      max_slope_deg);
  const HeightGrid grid = WholeLevel(q, level);
  const std::vector<float> slope = SlopeDegrees(grid);
  // small grids are drawn with square blocks so the map stays readable
  const int zoom = std::max(1, kMinMapSide / std::max(grid.width(), grid.height()));
  const int w = grid.width() * zoom, h = grid.height() * zoom;
  const int scale = std::max(1, std::min(w, h) / 150);
  const int legend = 40 * scale;
  RgbImage img{w + legend, std::max(h, 80 * scale), {}};
  img.rgb.assign(static_cast<size_t>(img.width) * img.height * 3, 255);
  for (int j = 0; j < grid.height(); ++j) {
    for (int i = 0; i < grid.width(); ++i) {
      const float s = slope[grid.Index(i, j)];
      uint8_t c[3] = {kNoDataRgb[0], kNoDataRgb[1], kNoDataRgb[2]};
      if (std::isfinite(s)) Ramp(s / max_slope_deg, c);
      for (int dy = 0; dy < zoom; ++dy)
        for (int dx = 0; dx < zoom; ++dx) img.Put(i * zoom + dx, h - 1 - (j * zoom + dy), c[0], c[1], c[2]);
    }
  }
  // legend: a colour bar with a label every tenth of the range, then NoData
  const int bar_x = w + 4 * scale, bar_w = 6 * scale, bar_top = 4 * scale, bar_h = img.height - 24 * scale;
  for (int y = 0; y < bar_h; ++y) {
    uint8_t c[3];
    Ramp(1.0 - static_cast<double>(y) / (bar_h - 1), c);
    for (int x = 0; x < bar_w; ++x) img.Put(bar_x + x, bar_top + y, c[0], c[1], c[2]);
  }
  const double step = max_slope_deg <= 10 ? 1 : max_slope_deg <= 30 ? 5 : 10;
  for (double v = 0; v <= max_slope_deg + 1e-9; v += step) {
    const int y = bar_top + static_cast<int>(std::lround((1.0 - v / max_slope_deg) * (bar_h - 1)));
    for (int x = 0; x < 2 * scale; ++x) img.Put(bar_x + bar_w + x, y, 0, 0, 0);
    DrawText(&img, bar_x + bar_w + 3 * scale, y - 2 * scale, std::to_string(static_cast<int>(v)) + "o", scale);
  }
  const int nd_y = img.height - 14 * scale;
  for (int y = 0; y < 8 * scale; ++y)
    for (int x = 0; x < bar_w; ++x) img.Put(bar_x + x, nd_y + y, kNoDataRgb[0], kNoDataRgb[1], kNoDataRgb[2]);
  DrawText(&img, bar_x + bar_w + 3 * scale, nd_y + scale, "ND", scale);
  return img;
}

RgbImage ShadedRelief(TerrainQuery* q, int level, double sun_azimuth_deg, double sun_elevation_deg) {
  const HeightGrid grid = WholeLevel(q, level);
  const GridGeometry& g = grid.geometry();
  const int w = grid.width(), h = grid.height();
  const int zoom = std::max(1, kMinMapSide / std::max(w, h));
  const double az = sun_azimuth_deg / kRad, el = sun_elevation_deg / kRad;
  // sun direction in x east, y north, z up
  const double sx = std::sin(az) * std::cos(el), sy = std::cos(az) * std::cos(el), sz = std::sin(el);
  RgbImage img{w * zoom, h * zoom, std::vector<uint8_t>(static_cast<size_t>(w) * h * zoom * zoom * 3)};
  const auto put = [&](int i, int j, uint8_t r, uint8_t gg, uint8_t b) {
    for (int dy = 0; dy < zoom; ++dy)
      for (int dx = 0; dx < zoom; ++dx) img.Put(i * zoom + dx, (h - 1 - j) * zoom + dy, r, gg, b);
  };
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const int il = std::max(0, i - 1), ir = std::min(w - 1, i + 1);
      const int jd = std::max(0, j - 1), ju = std::min(h - 1, j + 1);
      if (!grid.valid(i, j) || !grid.valid(il, j) || !grid.valid(ir, j) || !grid.valid(i, jd) ||
          !grid.valid(i, ju)) {
        put(i, j, kNoDataRgb[0], kNoDataRgb[1], kNoDataRgb[2]);
        continue;
      }
      const double dzdx = (grid.z(ir, j) - grid.z(il, j)) / ((ir - il) * g.spacing_x);
      const double dzdy = (grid.z(i, ju) - grid.z(i, jd)) / ((ju - jd) * g.spacing_y);
      const double n = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1);
      const double lit = std::max(0.0, (-dzdx * sx - dzdy * sy + sz) / n);
      const auto v = static_cast<uint8_t>(std::lround(20 + 235 * lit));
      put(i, j, v, v, v);
    }
  }
  return img;
}

}  // namespace selene::terrain
