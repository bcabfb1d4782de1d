// Statistics measured on generated terrain, checked against the published
// figures the generator is meant to reproduce (seed 001, "Lunar rover virtual
// simulation", section 5): Table 1 crater shapes, the b = 1.8 crater
// size-frequency exponent, Table 2 Surveyor 3 rock counts, and the fBm
// variogram law <dz^2> ~ dr^(2H). The reference numbers are written out here
// from the paper, not taken from the code under test.
#include "selene/terrain/synthetic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::terrain {
namespace {

// Seed 001 Table 1: depth / diameter and rim height / diameter per class.
struct Table1Row {
  CraterClass cls;
  double depth_lo, depth_hi, rim_lo, rim_hi;
};
constexpr std::array<Table1Row, 3> kTable1 = {{
    {CraterClass::kFresh, 0.23, 0.25, 0.022, 0.06},
    {CraterClass::kYoung, 0.17, 0.19, 0.016, 0.045},
    {CraterClass::kMature, 0.11, 0.13, 0.008, 0.03},
}};

// Seed 001 Table 2: Surveyor 3 blocks per 100 m^2 by height h (m); the
// paper's "3~4" is taken as 3.5.
struct Table2Row {
  double h_lo, h_hi, per_100m2;
};
constexpr std::array<Table2Row, 3> kTable2 = {{
    {0.06, 0.25, 100.0},
    {0.25, 0.50, 3.5},
    {0.50, 1e9, 0.6},
}};
int RockClassOf(double h) {
  for (int c = 0; c < 3; ++c) {
    if (h > kTable2[static_cast<size_t>(c)].h_lo && h <= kTable2[static_cast<size_t>(c)].h_hi) return c;
  }
  return -1;
}

SyntheticParams FlatPlain(int size, double spacing_m) {
  SyntheticParams p;
  p.size = size;
  p.spacing_m = spacing_m;
  p.fbm_rms_m = 0.0;
  p.crater_density_c = 0.0;
  p.rocks = false;
  return p;
}

// Least-squares slope of y against x.
double Slope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    sx += x[k], sy += y[k], sxx += x[k] * x[k], sxy += x[k] * y[k];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// Slope of log N(>= D) against log D, at log-spaced D in [d_lo, d_hi].
double CumulativeExponent(std::vector<double> diameters, double d_lo, double d_hi) {
  std::sort(diameters.begin(), diameters.end());
  std::vector<double> lx, ly;
  constexpr int kPoints = 12;
  for (int k = 0; k < kPoints; ++k) {
    const double d = d_lo * std::pow(d_hi / d_lo, k / (kPoints - 1.0));
    const auto above = diameters.end() - std::lower_bound(diameters.begin(), diameters.end(), d);
    lx.push_back(std::log(d));
    ly.push_back(std::log(static_cast<double>(above)));
  }
  return -Slope(lx, ly);
}

// A local minimum with tie-break on index, so a flat patch gives none and a
// floor exactly between two posts gives one.
bool IsLocalMin(const HeightGrid& g, int i, int j) {
  const float z = g.z(i, j);
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      if (di == 0 && dj == 0) continue;
      const float o = g.z(i + di, j + dj);
      const bool earlier = dj < 0 || (dj == 0 && di < 0);
      if (earlier ? o <= z : o < z) return false;
    }
  }
  return true;
}
bool IsLocalMax(const HeightGrid& g, int i, int j) {
  const float z = g.z(i, j);
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      if (di == 0 && dj == 0) continue;
      const float o = g.z(i + di, j + dj);
      const bool earlier = dj < 0 || (dj == 0 && di < 0);
      if (earlier ? o >= z : o > z) return false;
    }
  }
  return true;
}

// Crater detection from heights alone. Every local minimum is a candidate
// floor, its centre refined to sub-post precision by a parabola through the
// three posts along x and along y. 16 rays from it climb to the first crest
// (the first point the ray has fallen 2% of the relief below its running
// maximum); that gives a rough rim radius. The rim crest is then located on
// the posts themselves: in each of 16 sectors the highest post within 30% of
// the rough radius; the diameter is twice the median distance of those posts.
// Candidates whose relief (median crest height - floor) is under 8% of the
// diameter are not craters (the shallowest Table 1 crater has
// (depth + rim) / D = 0.118).
struct DetectedCrater {
  double x, y, diameter;
};
std::vector<DetectedCrater> DetectCraters(const HeightGrid& g) {
  std::vector<DetectedCrater> found;
  const double s = g.geometry().spacing_x;
  constexpr int kRays = 16;
  auto vertex = [](double zm, double z0, double zp) {
    const double c = zm - 2 * z0 + zp;
    return c > 0 ? 0.5 * (zm - zp) / c : 0.0;
  };
  for (int j = 1; j + 1 < g.height(); ++j) {
    for (int i = 1; i + 1 < g.width(); ++i) {
      if (!IsLocalMin(g, i, j)) continue;
      const double floor = g.z(i, j);
      const double x0 = g.geometry().X(i + vertex(g.z(i - 1, j), floor, g.z(i + 1, j)));
      const double y0 = g.geometry().Y(j + vertex(g.z(i, j - 1), floor, g.z(i, j + 1)));
      std::vector<double> rough;
      for (int k = 0; k < kRays; ++k) {
        const double a = 2.0 * std::numbers::pi * k / kRays;
        const double ux = std::cos(a), uy = std::sin(a);
        double best = floor, best_r = 0.0;
        for (double r = 0.5 * s;; r += 0.5 * s) {
          const auto z = g.Sample(x0 + r * ux, y0 + r * uy);
          if (!z) break;  // left the grid before a crest
          if (*z > best) best = *z, best_r = r;
          if (*z < best - 0.02 * (best - floor)) {
            rough.push_back(best_r);
            break;
          }
        }
      }
      // a round bowl: nearly every ray finds a crest, at nearly the same range
      if (rough.size() < kRays - kRays / 4) continue;
      std::sort(rough.begin(), rough.end());
      const double r0 = rough[rough.size() / 2];
      if (r0 < s || rough[rough.size() * 3 / 4] - rough[rough.size() / 4] > 0.25 * r0) continue;
      // highest post per sector near the rough rim
      std::array<double, kRays> top_z, top_r;
      top_z.fill(-1e30), top_r.fill(-1);
      const int span = static_cast<int>(std::ceil(1.3 * r0 / s));
      for (int dj = -span; dj <= span; ++dj) {
        for (int di = -span; di <= span; ++di) {
          const int pi = i + di, pj = j + dj;
          if (pi < 0 || pj < 0 || pi >= g.width() || pj >= g.height()) continue;
          const double dx = g.geometry().X(pi) - x0, dy = g.geometry().Y(pj) - y0, d = std::hypot(dx, dy);
          if (d < 0.7 * r0 || d > 1.3 * r0) continue;
          double a = std::atan2(dy, dx);
          if (a < 0) a += 2 * std::numbers::pi;
          const auto sector =
              std::min<size_t>(kRays - 1, static_cast<size_t>(a / (2 * std::numbers::pi) * kRays));
          if (g.z(pi, pj) > top_z[sector]) top_z[sector] = g.z(pi, pj), top_r[sector] = d;
        }
      }
      std::vector<double> crest_r, crest_z;
      for (int k = 0; k < kRays; ++k) {
        if (top_r[static_cast<size_t>(k)] > 0)
          crest_r.push_back(top_r[static_cast<size_t>(k)]), crest_z.push_back(top_z[static_cast<size_t>(k)]);
      }
      if (crest_r.size() < kRays / 2) continue;
      const auto mid = static_cast<std::ptrdiff_t>(crest_r.size() / 2);
      std::nth_element(crest_r.begin(), crest_r.begin() + mid, crest_r.end());
      std::nth_element(crest_z.begin(), crest_z.begin() + mid, crest_z.end());
      const double d = 2.0 * crest_r[static_cast<size_t>(mid)];
      if ((crest_z[static_cast<size_t>(mid)] - floor) < 0.08 * d) continue;
      found.push_back({x0, y0, d});
    }
  }
  return found;
}

// Variogram <(z(r + k s) - z(r))^2> over lags along x and y.
double Variogram(const HeightGrid& g, int lag) {
  double sum = 0.0;
  size_t n = 0;
  for (int j = 0; j < g.height(); ++j) {
    for (int i = 0; i < g.width(); ++i) {
      if (i + lag < g.width()) {
        const double d = g.z(i + lag, j) - g.z(i, j);
        sum += d * d, ++n;
      }
      if (j + lag < g.height()) {
        const double d = g.z(i, j + lag) - g.z(i, j);
        sum += d * d, ++n;
      }
    }
  }
  return sum / static_cast<double>(n);
}

// ---- crater shapes (Table 1) ----

// A flat plain with sparse craters; each crater whose ejecta footprint (2 R)
// touches no other's and lies inside the grid is measured from the heights:
//   depth = -(lowest post within R of the centre)     (the plain is z = 0)
//   rim   =   highest post within 1.5 R of the centre
// and both are divided by the diameter. Discretisation tolerance: the floor
// post is at most s / sqrt(2) from the centre, so on the parabolic bowl the
// floor reads high by at most (depth + rim) (s / sqrt(2) / R)^2 <= 0.0016 D
// for D >= 10 m at s = 0.5 m; the rim crest is sampled by ~100 posts along
// the ring and reads within ~0.001 D. Tolerance on each ratio: 0.002.
TEST(SyntheticCraters, ShapeRatiosMeasuredFromHeightsFallInTable1Ranges) {
  SyntheticParams p = FlatPlain(2048, 0.5);
  p.seed = 11;
  p.crater_density_c = 0.02;
  p.crater_min_diameter_m = 10.0;
  p.crater_max_diameter_m = 30.0;
  p.crater_fresh_fraction = p.crater_young_fraction = 1.0 / 3.0;
  p.crater_mature_fraction = 1.0 - 2.0 / 3.0;
  const SyntheticTerrain t = GenerateSynthetic(p);
  const HeightGrid& g = t.grid;
  const double s = p.spacing_m, extent = g.geometry().size_x();
  constexpr double kTol = 0.002;

  std::array<std::vector<double>, 3> depth_ratio, rim_ratio;
  for (size_t a = 0; a < t.craters.size(); ++a) {
    const Crater& c = t.craters[a];
    const double r = 0.5 * c.diameter;
    bool isolated =
        c.x - 2 * r > s && c.y - 2 * r > s && c.x + 2 * r < extent - s && c.y + 2 * r < extent - s;
    for (size_t b = 0; b < t.craters.size() && isolated; ++b) {
      if (b == a) continue;
      const Crater& o = t.craters[b];
      isolated = std::hypot(o.x - c.x, o.y - c.y) > 2 * r + o.diameter + 2 * s;
    }
    if (!isolated) continue;

    double lowest = 1e9, highest = -1e9, highest_r = 0;
    for (int j = static_cast<int>((c.y - 1.5 * r) / s); j <= static_cast<int>((c.y + 1.5 * r) / s) + 1; ++j) {
      for (int i = static_cast<int>((c.x - 1.5 * r) / s); i <= static_cast<int>((c.x + 1.5 * r) / s) + 1;
           ++i) {
        const double d = std::hypot(i * s - c.x, j * s - c.y);
        if (d <= r) lowest = std::min<double>(lowest, g.z(i, j));
        if (d <= 1.5 * r && g.z(i, j) > highest) highest = g.z(i, j), highest_r = d;
      }
    }
    // the crest is where the listed diameter says
    EXPECT_NEAR(highest_r, r, s) << "crater " << a << " D " << c.diameter;
    const auto k = static_cast<size_t>(c.cls);
    depth_ratio[k].push_back(-lowest / c.diameter);
    rim_ratio[k].push_back(highest / c.diameter);
  }

  for (const Table1Row& row : kTable1) {
    const auto k = static_cast<size_t>(row.cls);
    const auto& dr = depth_ratio[k];
    const auto& rr = rim_ratio[k];
    ASSERT_GE(dr.size(), 20u) << CraterClassName(row.cls);
    const auto [dmin, dmax] = std::minmax_element(dr.begin(), dr.end());
    const auto [rmin, rmax] = std::minmax_element(rr.begin(), rr.end());
    std::printf(
        "[ table 1 ] %-6s n=%3zu depth/D %.4f..%.4f (paper %.2f..%.2f)  rim/D %.4f..%.4f (paper "
        "%.3f..%.3f)\n",
        CraterClassName(row.cls), dr.size(), *dmin, *dmax, row.depth_lo, row.depth_hi, *rmin, *rmax,
        row.rim_lo, row.rim_hi);
    EXPECT_GE(*dmin, row.depth_lo - kTol) << CraterClassName(row.cls);
    EXPECT_LE(*dmax, row.depth_hi + kTol) << CraterClassName(row.cls);
    EXPECT_GE(*rmin, row.rim_lo - kTol) << CraterClassName(row.cls);
    EXPECT_LE(*rmax, row.rim_hi + kTol) << CraterClassName(row.cls);
    // the ratios are spread over the range, not pinned to one value
    EXPECT_LT(*dmin, row.depth_lo + 0.4 * (row.depth_hi - row.depth_lo)) << CraterClassName(row.cls);
    EXPECT_GT(*dmax, row.depth_lo + 0.6 * (row.depth_hi - row.depth_lo)) << CraterClassName(row.cls);
    EXPECT_LT(*rmin, row.rim_lo + 0.4 * (row.rim_hi - row.rim_lo)) << CraterClassName(row.cls);
    EXPECT_GT(*rmax, row.rim_lo + 0.6 * (row.rim_hi - row.rim_lo)) << CraterClassName(row.cls);
  }
}

// Seed 001 eq. (1), (2): H = 0.196 D^1.01 km, Hr = 0.036 D^1.014 km. Values
// worked by hand: 10^1.01 = 10.23293, 10^1.014 = 10.32761.
TEST(SyntheticCraters, PaperDepthAndRimFormulas) {
  EXPECT_NEAR(CraterDepthFromDiameter(1000.0), 196.0, 1e-9);
  EXPECT_NEAR(RimHeightFromDiameter(1000.0), 36.0, 1e-9);
  EXPECT_NEAR(CraterDepthFromDiameter(10000.0), 196.0 * 10.23293, 0.01);
  EXPECT_NEAR(RimHeightFromDiameter(10000.0), 36.0 * 10.32761, 0.01);
  EXPECT_THROW(CraterDepthFromDiameter(0.0), Error);
  EXPECT_THROW(CraterDepthFromDiameter(11000.0), Error);
  EXPECT_NO_THROW(RimHeightFromDiameter(15000.0));
  EXPECT_THROW(RimHeightFromDiameter(21000.0), Error);
}

// ---- crater size-frequency (eq. 3, b = 1.8) ----

// The generated list: ~37,000 craters of 2 m..2 km; fitted over 2..50 m,
// where truncation at 2 km changes N by under 0.3%. Also the class mix.
TEST(SyntheticCraters, SizeFrequencyExponentOfListIsPaperValue) {
  SyntheticParams p = FlatPlain(256, 2.0);
  p.seed = 5;
  p.crater_density_c = 0.5;
  p.crater_min_diameter_m = 2.0;
  p.crater_max_diameter_m = 2000.0;
  const SyntheticTerrain t = GenerateSynthetic(p);
  std::vector<double> d;
  std::array<double, 3> per_class{};
  for (const Crater& c : t.craters) d.push_back(c.diameter), ++per_class[static_cast<size_t>(c.cls)];
  const double b = CumulativeExponent(d, 2.0, 50.0);
  std::printf("[ eq. 3 ] %zu craters in list, fitted b = %.4f (paper 1.8)\n", d.size(), b);
  EXPECT_NEAR(b, 1.8, 0.1);
  // class fractions within 4 binomial sigma
  const double n = static_cast<double>(t.craters.size());
  const std::array<double, 3> want = {p.crater_fresh_fraction, p.crater_young_fraction,
                                      p.crater_mature_fraction};
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(per_class[k], want[k] * n, 4 * std::sqrt(n * want[k] * (1 - want[k]))) << k;
  }
}

// Craters found in the heights alone (DetectCraters above) on a flat plain
// 4 km x 4 km, about 17,000 craters of 4..500 m, then the same fit over
// 5..32 m of the detected diameters. Detection misses about a fifth of the
// craters (those wiped out or badly reshaped by later ones), roughly
// independently of size.
TEST(SyntheticCraters, SizeFrequencyExponentOfCratersDetectedInTerrainIsPaperValue) {
  SyntheticParams p = FlatPlain(8192, 0.5);
  p.seed = 3;
  p.crater_density_c = 0.02;
  p.crater_min_diameter_m = 4.0;
  p.crater_max_diameter_m = 500.0;
  const SyntheticTerrain t = GenerateSynthetic(p);
  const std::vector<DetectedCrater> found = DetectCraters(t.grid);
  std::vector<double> d;
  for (const DetectedCrater& c : found) d.push_back(c.diameter);
  const double b = CumulativeExponent(d, 5.0, 32.0);
  const auto listed =
      std::count_if(t.craters.begin(), t.craters.end(), [](const Crater& c) { return c.diameter >= 8; });
  const auto detected = std::count_if(d.begin(), d.end(), [](double x) { return x >= 8; });
  std::printf(
      "[ eq. 3 ] %zu craters detected in terrain (%ld >= 8 m, %ld listed), fitted b = %.4f (paper 1.8)\n",
      d.size(), static_cast<long>(detected), static_cast<long>(listed), b);
  EXPECT_NEAR(b, 1.8, 0.1);
  // most craters survive as recognisable bowls, and few false ones are found
  EXPECT_GT(static_cast<double>(detected), 0.6 * static_cast<double>(listed));
  EXPECT_LT(static_cast<double>(detected), 1.05 * static_cast<double>(listed));
}

// ---- rocks (Table 2) ----

// Per class, the count per 100 m^2 in the rock list is within 4 Poisson
// sigma of the Surveyor 3 figure; and every rock large enough to cover a post
// at 0.5 m spacing is in the heights with its dome height.
TEST(SyntheticRocks, ListCountsPerClassMatchSurveyor3) {
  SyntheticParams p;  // defaults: 1024^2 posts at 0.5 m, fBm and craters on
  p.seed = 21;
  const SyntheticTerrain t = GenerateSynthetic(p);
  const double area = t.grid.geometry().size_x() * t.grid.geometry().size_y();
  std::array<double, 3> count{};
  for (const Rock& r : t.rocks) {
    const int c = RockClassOf(r.height);
    ASSERT_GE(c, 0) << r.height;
    ++count[static_cast<size_t>(c)];
  }
  for (size_t c = 0; c < 3; ++c) {
    const double mu = kTable2[c].per_100m2 * area / 100.0;
    std::printf("[ table 2 ] list class %zu: %.3f per 100 m^2 (paper %.1f, 4 sigma %.3f)\n", c,
                count[c] * 100.0 / area, kTable2[c].per_100m2, 4 * std::sqrt(mu) * 100.0 / area);
    EXPECT_NEAR(count[c], mu, 4 * std::sqrt(mu)) << c;
  }

  SyntheticParams bare = p;
  bare.rocks = false;
  const SyntheticTerrain u = GenerateSynthetic(bare);
  int checked = 0;
  for (const Rock& r : t.rocks) {
    const double a = 0.5 * r.diameter;
    const int i = static_cast<int>(std::lround(r.x / p.spacing_m)),
              j = static_cast<int>(std::lround(r.y / p.spacing_m));
    const double d = std::hypot(i * p.spacing_m - r.x, j * p.spacing_m - r.y);
    if (d >= 0.5 * a) continue;
    const double dome = r.height * std::sqrt(1.0 - (d / a) * (d / a));  // half-ellipsoid
    // rocks can overlap, so the rise is at least this rock's dome
    EXPECT_GE(t.grid.z(i, j) - u.grid.z(i, j), dome - 1e-4) << r.x << " " << r.y;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

// Rocks found in the heights alone, on a flat plain: each dome has one local
// maximum whose height is the rock's to within the discretisation (the
// nearest post is at most s / sqrt(2) from the top). Counts per class within 4
// Poisson sigma of Table 2, on two patches:
//  - 41 m x 41 m at 1 cm spacing, where every 60 mm rock covers posts and the
//    top of one >= 120 mm across reads within 0.7% of its height: classes
//    60..250 mm and 250..500 mm;
//  - 205 m x 205 m at 5 cm spacing, enough area for the rare large blocks
//    (a rock >= 250 mm reads within 0.4%): classes 250..500 mm and > 500 mm.
// About 3% of the small rocks are hidden inside larger domes (the heights are
// the union of the rocks), well inside 4 sigma on the small patch.
TEST(SyntheticRocks, RocksDetectedInTerrainMatchSurveyor3) {
  struct Patch {
    int size;
    double spacing_m;
    int first_class, last_class;
  };
  for (const Patch& patch : {Patch{4096, 0.01, 0, 1}, Patch{4096, 0.05, 1, 2}}) {
    SyntheticParams p = FlatPlain(patch.size, patch.spacing_m);
    p.seed = 9;
    p.rocks = true;
    const SyntheticTerrain t = GenerateSynthetic(p);
    const HeightGrid& g = t.grid;
    std::array<double, 3> count{};
    for (int j = 1; j + 1 < g.height(); ++j) {
      for (int i = 1; i + 1 < g.width(); ++i) {
        // a top may read up to 0.7% low, so the 60 mm floor is taken that much lower
        if (g.z(i, j) <= 0.06f * 0.993f || !IsLocalMax(g, i, j)) continue;
        const int c = RockClassOf(std::max(0.0601, static_cast<double>(g.z(i, j))));
        if (c >= 0) ++count[static_cast<size_t>(c)];
      }
    }
    const double area = g.geometry().size_x() * g.geometry().size_y();
    for (int c = patch.first_class; c <= patch.last_class; ++c) {
      const auto k = static_cast<size_t>(c);
      const double mu = kTable2[k].per_100m2 * area / 100.0;
      std::printf(
          "[ table 2 ] terrain %.0f m^2 at %.2f m, class %d: %.3f per 100 m^2 (paper %.1f, 4 sigma %.3f)\n",
          area, p.spacing_m, c, count[k] * 100.0 / area, kTable2[k].per_100m2,
          4 * std::sqrt(mu) * 100.0 / area);
      EXPECT_NEAR(count[k], mu, 4 * std::sqrt(mu)) << c << " at " << p.spacing_m;
    }
  }
}

// ---- fBm base ----

// The measured variogram's log-log slope over lags 1..32 m (2..64 posts, up
// to 1/16 of the grid) is 2H (seed 001 section 5: <dV^2> ~ dr^(2H)), and the
// RMS height is as asked. A single terrain's slope scatters about 2H because
// its largest scales are few and random (for H = 0.8 by about 0.06 at this
// size), so the slope is the mean over four seeds.
TEST(SyntheticFbm, VariogramSlopeIsTwiceHurst) {
  for (double hurst : {0.3, 0.5, 0.8}) {
    double mean_slope = 0.0;
    constexpr int kSeeds = 4;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      SyntheticParams p = FlatPlain(1024, 0.5);
      p.seed = static_cast<uint64_t>(seed);
      p.hurst = hurst;
      p.fbm_rms_m = 2.0;
      const SyntheticTerrain t = GenerateSynthetic(p);
      std::vector<double> lx, ly;
      for (int lag : {2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64}) {
        lx.push_back(std::log(lag * p.spacing_m));
        ly.push_back(std::log(Variogram(t.grid, lag)));
      }
      const double slope = Slope(lx, ly);
      mean_slope += slope / kSeeds;
      double sq = 0, sum = 0;
      for (size_t k = 0; k < t.grid.size(); ++k) {
        const double z = t.grid.data()[k];
        sum += z, sq += z * z;
      }
      const double n = static_cast<double>(t.grid.size());
      const double rms = std::sqrt(sq / n - (sum / n) * (sum / n));
      std::printf("[ fBm ] H = %.1f seed %d: variogram slope %.4f, rms %.4f m\n", hurst, seed, slope, rms);
      EXPECT_NEAR(rms, 2.0, 1e-3) << hurst;
    }
    std::printf("[ fBm ] H = %.1f: mean variogram slope %.4f (2H = %.1f)\n", hurst, mean_slope, 2 * hurst);
    EXPECT_NEAR(mean_slope, 2 * hurst, 0.1) << hurst;
  }
}

// ---- lava-flow edge ----

TEST(SyntheticLavaFlow, PlateauHeightAndEdgeSlope) {
  SyntheticParams p = FlatPlain(512, 0.5);
  p.lava_flow = true;
  p.lava_flow_height_m = 15.0;
  p.lava_flow_edge_slope_deg = 35.0;
  p.lava_flow_azimuth_deg = 90.0;  // flow to the north of the line y = L / 2
  const SyntheticTerrain t = GenerateSynthetic(p);
  const HeightGrid& g = t.grid;
  double steepest = 0.0;
  for (int j = 0; j + 1 < g.height(); ++j) {
    steepest = std::max(steepest, (g.z(7, j + 1) - g.z(7, j)) / p.spacing_m);
    ASSERT_EQ(g.z(7, j), g.z(300, j)) << j;  // the edge runs east-west
  }
  EXPECT_NEAR(g.z(7, 0), 0.0, 1e-3);
  EXPECT_NEAR(g.z(7, g.height() - 1), 15.0, 1e-3);
  EXPECT_NEAR(steepest, std::tan(35.0 * std::numbers::pi / 180.0), 0.02);
  EXPECT_NEAR(g.z(7, 256), 7.5, 0.5);

  p.lava_flow_azimuth_deg = 0.0;  // flow to the east
  const SyntheticTerrain e = GenerateSynthetic(p);
  EXPECT_NEAR(e.grid.z(0, 9), 0.0, 1e-3);
  EXPECT_NEAR(e.grid.z(511, 9), 15.0, 1e-3);
}

// ---- determinism, grid contract, parameter checks ----

TEST(Synthetic, SameSeedIsBitIdenticalOtherSeedDiffers) {
  SyntheticParams p;
  p.size = 512;
  p.lava_flow = true;
  p.seed = 77;
  const SyntheticTerrain a = GenerateSynthetic(p);
  const SyntheticTerrain b = GenerateSynthetic(p);
  ASSERT_EQ(a.grid.size(), b.grid.size());
  EXPECT_EQ(std::memcmp(a.grid.data(), b.grid.data(), a.grid.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(a.grid.flags_data(), b.grid.flags_data(), a.grid.size()), 0);
  ASSERT_EQ(a.craters.size(), b.craters.size());
  for (size_t k = 0; k < a.craters.size(); ++k) {
    const Crater &u = a.craters[k], &v = b.craters[k];
    ASSERT_TRUE(u.x == v.x && u.y == v.y && u.diameter == v.diameter && u.depth == v.depth &&
                u.rim_height == v.rim_height && u.cls == v.cls)
        << k;
  }
  ASSERT_EQ(a.rocks.size(), b.rocks.size());
  for (size_t k = 0; k < a.rocks.size(); ++k) {
    const Rock &u = a.rocks[k], &v = b.rocks[k];
    ASSERT_TRUE(u.x == v.x && u.y == v.y && u.diameter == v.diameter && u.height == v.height) << k;
  }

  p.seed = 78;
  const SyntheticTerrain c = GenerateSynthetic(p);
  size_t same = 0;
  for (size_t k = 0; k < a.grid.size(); ++k) same += a.grid.data()[k] == c.grid.data()[k] ? 1 : 0;
  EXPECT_LT(same, a.grid.size() / 100);
  EXPECT_NE(a.craters.front().x, c.craters.front().x);
  EXPECT_NE(a.rocks.front().x, c.rocks.front().x);
}

TEST(Synthetic, GridGeometryAndFlags) {
  SyntheticParams p;
  p.size = 300;
  p.spacing_m = 0.25;
  const SyntheticTerrain t = GenerateSynthetic(p);
  const GridGeometry& g = t.grid.geometry();
  EXPECT_EQ(g.width, 300);
  EXPECT_EQ(g.height, 300);
  EXPECT_EQ(g.spacing_x, 0.25);
  EXPECT_EQ(g.spacing_y, 0.25);
  EXPECT_EQ(g.origin_x, 0.0);
  EXPECT_EQ(g.origin_y, 0.0);
  for (size_t k = 0; k < t.grid.size(); ++k) {
    ASSERT_EQ(t.grid.flags_data()[k], kValid | kSynthetic) << k;
    ASSERT_TRUE(std::isfinite(t.grid.data()[k])) << k;
  }
  EXPECT_EQ(t.grid.ValidFraction(), 1.0);
  // defaults give a visibly cratered, rocky surface
  EXPECT_GT(t.craters.size(), 5u);
  EXPECT_GT(t.rocks.size(), 1000u);
  for (const Crater& c : t.craters) {
    ASSERT_TRUE(c.x >= 0 && c.x <= g.size_x() && c.y >= 0 && c.y <= g.size_y());
  }
  // formation order: mature, then young, then fresh
  for (size_t k = 1; k < t.craters.size(); ++k) {
    auto rank = [](CraterClass c) {
      return c == CraterClass::kMature ? 0 : c == CraterClass::kYoung ? 1 : 2;
    };
    ASSERT_LE(rank(t.craters[k - 1].cls), rank(t.craters[k].cls)) << k;
  }
}

TEST(Synthetic, BadParametersThrowNamingTheParameter) {
  EXPECT_NO_THROW(ValidateSyntheticParams(SyntheticParams{}));
  struct Case {
    const char* name;
    std::function<void(SyntheticParams&)> set;
  };
  const std::vector<Case> cases = {
      {"size", [](SyntheticParams& p) { p.size = 15; }},
      {"size", [](SyntheticParams& p) { p.size = 8193; }},
      {"spacing_m", [](SyntheticParams& p) { p.spacing_m = 0.0; }},
      {"spacing_m", [](SyntheticParams& p) { p.spacing_m = std::nan(""); }},
      {"hurst", [](SyntheticParams& p) { p.hurst = 1.0; }},
      {"hurst", [](SyntheticParams& p) { p.hurst = 0.0; }},
      {"fbm_rms_m", [](SyntheticParams& p) { p.fbm_rms_m = -1.0; }},
      {"crater_density_c", [](SyntheticParams& p) { p.crater_density_c = -0.1; }},
      {"crater_density_c", [](SyntheticParams& p) { p.crater_density_c = 1000.0; }},  // too many to hold
      {"crater_b", [](SyntheticParams& p) { p.crater_b = 0.0; }},
      {"crater_min_diameter_m", [](SyntheticParams& p) { p.crater_min_diameter_m = 0.0; }},
      {"crater_max_diameter_m", [](SyntheticParams& p) { p.crater_max_diameter_m = 1.0; }},
      {"crater_max_diameter_m", [](SyntheticParams& p) { p.crater_max_diameter_m = 12000.0; }},
      {"crater_fresh_fraction", [](SyntheticParams& p) { p.crater_fresh_fraction = -0.1; }},
      {"crater_young_fraction", [](SyntheticParams& p) { p.crater_young_fraction = 1.5; }},
      {"crater_mature_fraction", [](SyntheticParams& p) { p.crater_mature_fraction = 0.5; }},  // sum != 1
      {"rock_density_scale", [](SyntheticParams& p) { p.rock_density_scale = -1.0; }},
      {"rock_density_scale", [](SyntheticParams& p) { p.size = 8192, p.rock_density_scale = 50.0; }},
      {"rock_max_height_m", [](SyntheticParams& p) { p.rock_max_height_m = 0.4; }},
      {"rock_diameter_to_height", [](SyntheticParams& p) { p.rock_diameter_to_height = 0.5; }},
      {"lava_flow_height_m", [](SyntheticParams& p) { p.lava_flow_height_m = 9.0; }},
      {"lava_flow_height_m", [](SyntheticParams& p) { p.lava_flow_height_m = 21.0; }},
      {"lava_flow_edge_slope_deg", [](SyntheticParams& p) { p.lava_flow_edge_slope_deg = 0.0; }},
      {"lava_flow_azimuth_deg",
       [](SyntheticParams& p) { p.lava_flow_azimuth_deg = std::numeric_limits<double>::infinity(); }},
      {"lava_flow_x_fraction", [](SyntheticParams& p) { p.lava_flow_x_fraction = 1.1; }},
      {"lava_flow_y_fraction", [](SyntheticParams& p) { p.lava_flow_y_fraction = -0.1; }},
  };
  for (const Case& c : cases) {
    SyntheticParams p;
    c.set(p);
    try {
      ValidateSyntheticParams(p);
      ADD_FAILURE() << c.name << ": no throw";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.name), std::string::npos) << e.what();
    }
    EXPECT_THROW(GenerateSynthetic(p), Error) << c.name;
  }
}

}  // namespace
}  // namespace selene::terrain
