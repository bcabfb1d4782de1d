// A regular grid of terrain heights with a per-post validity mask.
//
// Frame (the whole terrain module): world x east, y north, z up, metres.
// Post (i, j) stands at (origin_x + i * spacing_x, origin_y + j * spacing_y):
// i grows east, j grows north, rows are contiguous (x fastest) -- the layout
// a physics heightfield takes directly. Missing data is a cleared kValid
// flag (and a NaN height); it is never zero or flat.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

namespace selene::terrain {

enum PostFlag : uint8_t {
  kValid = 1,      // a height is known here
  kFilled = 2,     // the height was filled in by an explicit hole-filling step
  kSynthetic = 4,  // the height comes from procedural detail, not the source
};

struct GridGeometry {
  int width = 0;   // posts along x
  int height = 0;  // posts along y
  double spacing_x = 1.0;  // m between posts
  double spacing_y = 1.0;
  double origin_x = 0.0;   // world position of post (0, 0)
  double origin_y = 0.0;

  double X(double i) const { return origin_x + i * spacing_x; }
  double Y(double j) const { return origin_y + j * spacing_y; }
  // Fractional post coordinates of a world point.
  double I(double x) const { return (x - origin_x) / spacing_x; }
  double J(double y) const { return (y - origin_y) / spacing_y; }
  double size_x() const { return (width - 1) * spacing_x; }
  double size_y() const { return (height - 1) * spacing_y; }
  bool operator==(const GridGeometry&) const = default;
};

class HeightGrid {
 public:
  HeightGrid() = default;
  // All posts start missing.
  explicit HeightGrid(const GridGeometry& g)
      : g_(g),
        z_(static_cast<size_t>(g.width) * g.height, std::numeric_limits<float>::quiet_NaN()),
        flags_(static_cast<size_t>(g.width) * g.height, 0) {}

  const GridGeometry& geometry() const { return g_; }
  int width() const { return g_.width; }
  int height() const { return g_.height; }
  size_t size() const { return z_.size(); }
  size_t Index(int i, int j) const { return static_cast<size_t>(j) * g_.width + i; }

  float z(int i, int j) const { return z_[Index(i, j)]; }
  uint8_t flags(int i, int j) const { return flags_[Index(i, j)]; }
  bool valid(int i, int j) const { return flags_[Index(i, j)] & kValid; }
  void Set(int i, int j, float z, uint8_t flags = kValid) {
    z_[Index(i, j)] = z;
    flags_[Index(i, j)] = flags;
  }
  void SetMissing(int i, int j) { Set(i, j, std::numeric_limits<float>::quiet_NaN(), 0); }

  float* data() { return z_.data(); }
  const float* data() const { return z_.data(); }
  uint8_t* flags_data() { return flags_.data(); }
  const uint8_t* flags_data() const { return flags_.data(); }

  double ValidFraction() const {
    size_t n = 0;
    for (uint8_t f : flags_) n += (f & kValid) ? 1 : 0;
    return flags_.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(flags_.size());
  }

  // Bilinear height at a world point; no value when the point is outside
  // the grid or any of the four surrounding posts is missing.
  std::optional<double> Sample(double x, double y) const {
    const double fi = g_.I(x), fj = g_.J(y);
    if (!(fi >= 0 && fj >= 0 && fi <= g_.width - 1 && fj <= g_.height - 1)) return std::nullopt;
    const int i = std::min(static_cast<int>(fi), g_.width - 2 < 0 ? 0 : g_.width - 2);
    const int j = std::min(static_cast<int>(fj), g_.height - 2 < 0 ? 0 : g_.height - 2);
    const int i1 = std::min(i + 1, g_.width - 1), j1 = std::min(j + 1, g_.height - 1);
    if (!(valid(i, j) && valid(i1, j) && valid(i, j1) && valid(i1, j1))) return std::nullopt;
    const double u = fi - i, v = fj - j;
    return (1 - v) * ((1 - u) * z(i, j) + u * z(i1, j)) + v * ((1 - u) * z(i, j1) + u * z(i1, j1));
  }

 private:
  GridGeometry g_;
  std::vector<float> z_;
  std::vector<uint8_t> flags_;
};

}  // namespace selene::terrain
