#include "selene/terrain/refined_terrain.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/runtime/random.h"
#include "selene/terrain/synthetic.h"

namespace selene::terrain {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

uint64_t Hash(uint64_t seed, int64_t a, int64_t b, uint64_t salt) {
  return SplitMix64(SplitMix64(SplitMix64(seed ^ (salt * 0xd1b54a32d192ed03ULL)) ^ static_cast<uint64_t>(a)) ^ static_cast<uint64_t>(b));
}

// A small counter-based stream for one lattice cell.
class CellRandom {
 public:
  explicit CellRandom(uint64_t h) : state_(h) {}
  double Uniform() { return static_cast<double>(SplitMix64(state_++) >> 11) * 0x1.0p-53; }
  // Knuth's product method; fine for the small means used here.
  int Poisson(double mean) {
    const double limit = std::exp(-mean);
    double prod = Uniform();
    int n = 0;
    while (prod > limit && n < 64) {
      prod *= Uniform();
      ++n;
    }
    return n;
  }

 private:
  uint64_t state_;
};

double Fade5(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// 2-D gradient noise on the unit lattice (Perlin's construction): C1,
// zero at lattice points, seeded by the lattice hash.
double GradientNoise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double u = x - fx, v = y - fy;
  double corner[4];
  for (int k = 0; k < 4; ++k) {
    const int dx = k & 1, dy = k >> 1;
    const double angle = kTwoPi * static_cast<double>(Hash(seed, ix + dx, iy + dy, 1) >> 11) * 0x1.0p-53;
    corner[k] = std::cos(angle) * (u - dx) + std::sin(angle) * (v - dy);
  }
  const double su = Fade5(u), sv = Fade5(v);
  return (1 - sv) * ((1 - su) * corner[0] + su * corner[1]) + sv * ((1 - su) * corner[2] + su * corner[3]);
}

double CatmullRom(const double p[4], double t) {
  return 0.5 * (2 * p[1] + (-p[0] + p[2]) * t + (2 * p[0] - 5 * p[1] + 4 * p[2] - p[3]) * t * t +
                (-p[0] + 3 * p[1] - 3 * p[2] + p[3]) * t * t * t);
}

constexpr double kRockCell = 2.0;        // m; a rock of height h has radius h
constexpr double kRockMaxHeight = 1.0;   // m; caps Surveyor 3's open top class within one cell

}  // namespace

void ValidateRefinementParams(const RefinementParams& p) {
  SELENE_THROW_UNLESS(p.hurst > 0 && p.hurst < 1, "refinement hurst {} must lie in (0, 1)", p.hurst);
  SELENE_THROW_UNLESS(p.fbm_rms_m >= 0 && p.fbm_rms_m < 100, "refinement fbm_rms_m {} must lie in [0, 100) m",
                      p.fbm_rms_m);
  SELENE_THROW_UNLESS(p.min_wavelength_m >= 0.001 && p.min_wavelength_m <= 100,
                      "refinement min_wavelength_m {} must lie in [0.001, 100] m", p.min_wavelength_m);
  SELENE_THROW_UNLESS(p.crater_density_c >= 0 && p.crater_density_c < 10,
                      "refinement crater_density_c {} must lie in [0, 10) per m^2", p.crater_density_c);
  SELENE_THROW_UNLESS(p.crater_b > 0.5 && p.crater_b < 4, "refinement crater_b {} must lie in (0.5, 4)", p.crater_b);
  SELENE_THROW_UNLESS(p.crater_min_diameter_m > 0, "refinement crater_min_diameter_m must be positive");
  SELENE_THROW_UNLESS(p.rock_density_scale >= 0 && p.rock_density_scale <= 10,
                      "refinement rock_density_scale {} must lie in [0, 10]", p.rock_density_scale);
  SELENE_THROW_UNLESS(p.clearance > 0 && p.clearance < 0.5, "refinement clearance {} must lie in (0, 0.5) spacings",
                      p.clearance);
}

RefinedTerrain::RefinedTerrain(TerrainQuery* base, const RefinementParams& params) : base_(base), p_(params) {
  SELENE_DEMAND(base != nullptr);
  ValidateRefinementParams(p_);
  g_ = base->cache().index().levels.at(0).geometry;
  spacing_ = std::min(g_.spacing_x, g_.spacing_y);
  fbm_rms_ = p_.fbm_rms_m > 0 ? p_.fbm_rms_m : 0.02 * spacing_;
  // The RMS of one octave of gradient noise, measured once on a fixed
  // sample of points (the noise has no closed-form variance).
  CellRandom rnd(0x5e1e7e);
  double sum2 = 0;
  constexpr int kSamples = 20000;
  for (int k = 0; k < kSamples; ++k) {
    const double v = GradientNoise(1000 * rnd.Uniform(), 1000 * rnd.Uniform(), 7);
    sum2 += v * v;
  }
  noise_rms_ = std::sqrt(sum2 / kSamples);
  octaves_ = 0;
  for (double lambda = spacing_; lambda >= p_.min_wavelength_m && octaves_ < 30; lambda *= 0.5) ++octaves_;
}

double RefinedTerrain::Fade(double x, double y) const {
  const double fi = g_.I(x), fj = g_.J(y);
  const double dx = (fi - std::round(fi)) * g_.spacing_x, dy = (fj - std::round(fj)) * g_.spacing_y;
  const double t = std::hypot(dx, dy) / (p_.clearance * spacing_);
  return t >= 1 ? 1.0 : t * t * (3 - 2 * t);
}

double RefinedTerrain::Fbm(double x, double y) const {
  // dividing by the noise's own RMS makes fbm_rms the RMS of the octave
  // at the DEM's post spacing
  double sum = 0, lambda = spacing_, amp = fbm_rms_ / noise_rms_;
  const double gain = std::pow(0.5, p_.hurst);  // RMS ~ wavelength^H
  for (int o = 0; o < octaves_; ++o) {
    sum += amp * GradientNoise(x / lambda, y / lambda, p_.seed + 101 * static_cast<uint64_t>(o));
    lambda *= 0.5;
    amp *= gain;
  }
  return sum;
}

double RefinedTerrain::Craters(double x, double y) const {
  const double d_max = spacing_;  // larger craters are in the DEM already
  if (p_.crater_density_c <= 0 || p_.crater_min_diameter_m >= d_max) return 0.0;
  const double cell = d_max;  // a crater reaches at most 0.75 D from its centre
  const double a = std::pow(p_.crater_min_diameter_m, -p_.crater_b), b = std::pow(d_max, -p_.crater_b);
  const double mean = p_.crater_density_c * cell * cell * (a - b);
  const auto cx = static_cast<int64_t>(std::floor(x / cell)), cy = static_cast<int64_t>(std::floor(y / cell));
  double h = 0;
  for (int64_t j = cy - 1; j <= cy + 1; ++j) {
    for (int64_t i = cx - 1; i <= cx + 1; ++i) {
      CellRandom rnd(Hash(p_.seed, i, j, 2));
      const int n = std::min(rnd.Poisson(mean), 4);
      for (int k = 0; k < n; ++k) {
        const double px = (static_cast<double>(i) + rnd.Uniform()) * cell;
        const double py = (static_cast<double>(j) + rnd.Uniform()) * cell;
        // inverse transform of the truncated power law N(>D) ~ D^-b
        const double d = std::pow(a - rnd.Uniform() * (a - b), -1.0 / p_.crater_b);
        // young simple craters (seed 001 Table 1)
        const CraterShapeRange shape = CraterShapeFor(CraterClass::kYoung);
        const double depth = (shape.depth_ratio_min + (shape.depth_ratio_max - shape.depth_ratio_min) * rnd.Uniform()) * d;
        const double rim = (shape.rim_ratio_min + (shape.rim_ratio_max - shape.rim_ratio_min) * rnd.Uniform()) * d;
        const double r = std::hypot(x - px, y - py), radius = 0.5 * d;
        if (r < radius) {
          const double s = r / radius;
          h += -depth + (depth + rim) * s * s;  // bowl from the floor to the rim crest
        } else if (r < 1.5 * radius) {
          constexpr double kEdge = 1.0 / 3.375;  // (1 / 1.5)^3
          const double s = radius / r;
          h += rim * (s * s * s - kEdge) / (1 - kEdge);  // ejecta, zero at 1.5 R
        }
      }
    }
  }
  return h;
}

double RefinedTerrain::Rocks(double x, double y) const {
  if (p_.rock_density_scale <= 0) return 0.0;
  const auto cx = static_cast<int64_t>(std::floor(x / kRockCell)), cy = static_cast<int64_t>(std::floor(y / kRockCell));
  double h = 0;
  for (int64_t j = cy - 1; j <= cy + 1; ++j) {
    for (int64_t i = cx - 1; i <= cx + 1; ++i) {
      CellRandom rnd(Hash(p_.seed, i, j, 3));
      for (const RockHeightClass& rc : kSurveyor3Rocks) {
        const double h_min = rc.min_height_m, h_max = std::min(rc.max_height_m, kRockMaxHeight);
        const int n = rnd.Poisson(rc.per_100m2 / 100.0 * kRockCell * kRockCell * p_.rock_density_scale);
        for (int k = 0; k < n; ++k) {
          const double px = (static_cast<double>(i) + rnd.Uniform()) * kRockCell;
          const double py = (static_cast<double>(j) + rnd.Uniform()) * kRockCell;
          const double height = h_min * std::pow(h_max / h_min, rnd.Uniform());  // log-uniform
          if (height >= spacing_) continue;  // the DEM resolves it
          const double r = std::hypot(x - px, y - py);
          if (r < height) h += height * 0.5 * (1 + std::cos(std::numbers::pi * r / height));  // a smooth dome
        }
      }
    }
  }
  return h;
}

double RefinedTerrain::Detail(double x, double y) const {
  if (!p_.enabled) return 0.0;
  return Fbm(x, y) + Craters(x, y) + Rocks(x, y);
}

std::optional<double> RefinedTerrain::BaseHeight(double x, double y) {
  const double fi = g_.I(x), fj = g_.J(y);
  if (!(fi >= 0 && fj >= 0 && fi <= g_.width - 1 && fj <= g_.height - 1)) return std::nullopt;
  const int i = std::min(static_cast<int>(fi), g_.width - 2), j = std::min(static_cast<int>(fj), g_.height - 2);
  double rows[4];
  for (int b = 0; b < 4; ++b) {
    double p[4];
    const int jj = std::clamp(j - 1 + b, 0, g_.height - 1);
    for (int a = 0; a < 4; ++a) {
      float z;
      if (!base_->Post(0, std::clamp(i - 1 + a, 0, g_.width - 1), jj, &z)) return std::nullopt;
      p[a] = z;
    }
    rows[b] = CatmullRom(p, fi - i);
  }
  return CatmullRom(rows, fj - j);
}

std::optional<double> RefinedTerrain::Height(double x, double y) {
  const auto base = BaseHeight(x, y);
  if (!base || !p_.enabled) return base;
  return *base + Fade(x, y) * Detail(x, y);
}

std::optional<Eigen::Vector3d> RefinedTerrain::Normal(double x, double y) {
  const double h = 0.25 * std::min(p_.min_wavelength_m, spacing_);
  const auto e = Height(x + h, y), w = Height(x - h, y), n = Height(x, y + h), s = Height(x, y - h);
  if (!e || !w || !n || !s) return std::nullopt;
  return Eigen::Vector3d(-(*e - *w) / (2 * h), -(*n - *s) / (2 * h), 1.0).normalized();
}

HeightGrid RefinedTerrain::Window(double cx, double cy, double half_x, double half_y, double spacing) {
  SELENE_THROW_UNLESS(spacing > 0 && half_x > 0 && half_y > 0, "refined window needs positive sizes and spacing");
  GridGeometry w;
  w.width = static_cast<int>(std::ceil(2 * half_x / spacing)) + 1;
  w.height = static_cast<int>(std::ceil(2 * half_y / spacing)) + 1;
  SELENE_THROW_UNLESS(static_cast<double>(w.width) * w.height <= 1e8, "refined window of {}x{} posts is too large",
                      w.width, w.height);
  w.spacing_x = w.spacing_y = spacing;
  w.origin_x = cx - half_x;
  w.origin_y = cy - half_y;
  HeightGrid out(w);
  const uint8_t flags = p_.enabled ? (kValid | kSynthetic) : kValid;
  for (int j = 0; j < w.height; ++j) {
    for (int i = 0; i < w.width; ++i) {
      if (const auto h = Height(w.X(i), w.Y(j))) out.Set(i, j, static_cast<float>(*h), flags);
    }
  }
  return out;
}

}  // namespace selene::terrain
