#include "selene/terrain/synthetic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include <unsupported/Eigen/FFT>

#include "selene/runtime/check.h"
#include "selene/runtime/random.h"

namespace selene::terrain {
namespace {

// Table 1 of seed 001, "Shape of typical lunar craters".
constexpr std::array<CraterShapeRange, 3> kCraterShapes = {{
    {0.23, 0.25, 0.022, 0.060},  // fresh
    {0.17, 0.19, 0.016, 0.045},  // young
    {0.11, 0.13, 0.008, 0.030},  // mature
}};

// Table 2 of seed 001 (kSurveyor3Rocks), by name.
constexpr double kRockAreaM2 = 100.0;
constexpr double kRockClassAMin = kSurveyor3Rocks[0].min_height_m, kRockClassAMax = kSurveyor3Rocks[0].max_height_m;
constexpr double kRockClassACount = kSurveyor3Rocks[0].per_100m2;
constexpr double kRockClassBMax = kSurveyor3Rocks[1].max_height_m, kRockClassBCount = kSurveyor3Rocks[1].per_100m2;
constexpr double kRockClassCCount = kSurveyor3Rocks[2].per_100m2;

// Crater profile: the ejecta flank reaches this many radii from the centre.
constexpr double kEjectaExtentRadii = 2.0;

// Guards against parameter sets that would need an unreasonable amount of
// memory (32 bytes per listed rock, 48 per crater).
constexpr double kMaxExpectedCraters = 2e7;
constexpr double kMaxExpectedRocks = 5e7;

// Independent random streams per stage.
enum Stream : uint64_t { kStreamFbm = 1, kStreamCraters = 2, kStreamRocks = 3 };


// The seeded generator of the runtime (portable across platforms), with the
// distributions the terrain draws from on top.
class Rng : public Random {
 public:
  Rng(uint64_t seed, Stream stream) : Random(SplitMix64(seed ^ SplitMix64(stream))) {}

  // Poisson with mean mu >= 0. Knuth's product method below 10; above, the
  // transformed rejection method PTRS of Hormann (1993), "The transformed
  // rejection method for generating Poisson random variables", Insurance:
  // Mathematics and Economics 12, 39-45.
  int64_t Poisson(double mu) {
    if (mu <= 0.0) return 0;
    if (mu < 10.0) {
      const double limit = std::exp(-mu);
      int64_t k = 0;
      double prod = UniformPositive();
      while (prod > limit) {
        ++k;
        prod *= UniformPositive();
      }
      return k;
    }
    const double smu = std::sqrt(mu);
    const double b = 0.931 + 2.53 * smu;
    const double a = -0.059 + 0.02483 * b;
    const double inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
    const double vr = 0.9277 - 3.6224 / (b - 2.0);
    const double log_mu = std::log(mu);
    for (;;) {
      const double u = Uniform() - 0.5;
      const double v = Uniform();
      const double us = 0.5 - std::abs(u);
      const double k = std::floor((2.0 * a / us + b) * u + mu + 0.43);
      if (us >= 0.07 && v <= vr) return static_cast<int64_t>(k);
      if (k < 0.0 || (us < 0.013 && v > us)) continue;
      if (std::log(v) + std::log(inv_alpha) - std::log(a / (us * us) + b) <=
          -mu + k * log_mu - std::lgamma(k + 1.0)) {
        return static_cast<int64_t>(k);
      }
    }
  }

  // Truncated power law on [lo, hi] with cumulative N(>= x) proportional to
  // x^-q, by inverse transform of the truncated CDF.
  struct PowerLaw {
    PowerLaw(double lo, double hi, double q)
        : a(std::pow(lo, -q)), range(std::pow(lo, -q) - std::pow(hi, -q)), inv_q(-1.0 / q) {}
    double a, range, inv_q;
  };
  double Draw(const PowerLaw& law) { return std::pow(law.a - UniformPositive() * law.range, law.inv_q); }

};

double Extent(const SyntheticParams& p) { return (p.size - 1) * p.spacing_m; }

// Smallest 2^a 3^b 5^c >= n: sizes kissfft transforms efficiently.
int FftSize(int n) {
  for (int m = n;; ++m) {
    int r = m;
    for (int f : {2, 3, 5}) {
      while (r % f == 0) r /= f;
    }
    if (r == 1) return m;
  }
}

// ---- fBm base ----
//
// Spectral synthesis (Voss, "Random fractal forgeries", 1985; Saupe, in
// Peitgen & Saupe, "The Science of Fractal Images", 1988, ch. 2): a 2-D
// Gaussian field whose power spectrum falls as |w|^-(2H + 2) has increments
// with variance proportional to |dr|^(2H), the fBm of seed 001 section 5.
//
// The field is synthesised on a periodic m x m lattice (m = FftSize(size)) and
// the size x size corner kept. Plain spectral synthesis bends the variogram
// away from r^(2H) at both ends (for H = 0.8 on 512^2 its local log-log slope
// falls from 1.55 near one post to 1.12 between m/8 and m/4); two corrections
// make its expectation follow the power law, slope within 0.002 of 2H from one
// post to m/4 posts (checked against the exact lattice sum for H = 0.3, 0.8):
//  - aliasing: sampling a continuous fBm at the posts folds the power of all
//    frequencies w + n (n integer, w in cycles per post) onto w, so the power
//    used is S(w) + sum_{n != 0} S(w + n), S(w) = |w|^-(2H + 2). The sum is a
//    smooth function of w alone, tabulated once (AliasTable);
//  - the low-frequency deficit: the lattice sum misses the power near w = 0
//    (no mode at all in the central cell, and a poor midpoint rule in the
//    first rings). For lags r << m that missing power adds only an r^2 term
//    to the variogram, 2 pi^2 m^(2H) E(H) r^2 (with E(H) from
//    LowFrequencyDeficit), which is exactly the variogram of a random
//    gradient; one is added with that variance.
// Complex white noise is shaped and inverse transformed; the real part is a
// real field with the same (symmetrised) spectrum. The result is shifted to
// zero mean and scaled to the requested RMS over the kept grid.

// 8-point Gauss-Legendre rule on [-1, 1].
constexpr std::array<double, 8> kGaussX = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                           -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                           0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kGaussW = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                           0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                           0.2223810344533745, 0.1012285362903763};

// Integral of f(theta) over [0, pi/4], composite 8-point Gauss-Legendre.
template <typename F>
double OverEighthTurn(F f) {
  constexpr int kPieces = 8;
  const double h = 0.25 * std::numbers::pi / kPieces;
  double sum = 0.0;
  for (int piece = 0; piece < kPieces; ++piece) {
    for (size_t g = 0; g < kGaussX.size(); ++g)
      sum += kGaussW[g] * 0.5 * h * f((piece + 0.5 + 0.5 * kGaussX[g]) * h);
  }
  return sum;
}

// Integral of |q|^-e over the plane outside the square |qx|, |qy| <= a
// (e > 2): in polar form 8 times the integral over theta in [0, pi/4] of
// (a / cos theta)^(2 - e) / (e - 2).
double OutsideSquare(double a, double e) {
  return 8.0 * OverEighthTurn([&](double t) { return std::pow(a / std::cos(t), 2.0 - e) / (e - 2.0); });
}

// Sum over n != 0 of |w + n|^-(2H + 2) for w in [0, 1/2]^2, on a (kAlias + 1)^2
// table with bilinear interpolation: images with |nx|, |ny| <= 4 summed, the
// rest as the integral outside the square of half-width 4.5.
class AliasTable {
 public:
  static constexpr int kAlias = 128;
  explicit AliasTable(double hurst) : t_(static_cast<size_t>(kAlias + 1) * (kAlias + 1)) {
    const double e = 2.0 * hurst + 2.0;
    constexpr int kImages = 4;
    const double tail = OutsideSquare(kImages + 0.5, e);
    for (int b = 0; b <= kAlias; ++b) {
      for (int a = 0; a <= kAlias; ++a) {
        const double u = 0.5 * a / kAlias, v = 0.5 * b / kAlias;
        double sum = tail;
        for (int ny = -kImages; ny <= kImages; ++ny) {
          for (int nx = -kImages; nx <= kImages; ++nx) {
            if (nx == 0 && ny == 0) continue;
            sum += std::pow((u + nx) * (u + nx) + (v + ny) * (v + ny), -0.5 * e);
          }
        }
        t_[static_cast<size_t>(b) * (kAlias + 1) + a] = sum;
      }
    }
  }
  // u, v in [0, 1/2]
  double operator()(double u, double v) const {
    const double fu = 2.0 * kAlias * u, fv = 2.0 * kAlias * v;
    const int a = std::min(static_cast<int>(fu), kAlias - 1), b = std::min(static_cast<int>(fv), kAlias - 1);
    const double s = fu - a, t = fv - b;
    const auto at = [&](int i, int j) { return t_[static_cast<size_t>(j) * (kAlias + 1) + i]; };
    return (1 - t) * ((1 - s) * at(a, b) + s * at(a + 1, b)) +
           t * ((1 - s) * at(a, b + 1) + s * at(a + 1, b + 1));
  }

 private:
  std::vector<double> t_;
};

// E(H) = sum over unit lattice cells C_k of [ integral over C_k of |q|^-2H
// - |k|^-2H ], the k = 0 term being the integral alone: what the lattice's
// midpoint rule misses of the low-frequency power (in units of the r^2
// coefficient, see above). Cells with |kx|, |ky| <= 32 are integrated with an
// 8 x 8 Gauss rule; beyond, the midpoint error of a cell is (1/24) times the
// Laplacian, (2H)^2 |k|^-(2H + 2) / 24, whose integral outside radius 32.5 is
// (pi H / 6) 32.5^-2H.
double LowFrequencyDeficit(double hurst) {
  const double e = 2.0 * hurst;
  // central cell, in polar form: 8 times the integral over [0, pi/4] of
  // (0.5 / cos theta)^(2 - 2H) / (2 - 2H)
  double sum =
      8.0 * OverEighthTurn([&](double t) { return std::pow(0.5 / std::cos(t), 2.0 - e) / (2.0 - e); });
  constexpr int kCells = 32;
  for (int ky = -kCells; ky <= kCells; ++ky) {
    for (int kx = -kCells; kx <= kCells; ++kx) {
      if (kx == 0 && ky == 0) continue;
      double cell = 0.0;
      for (size_t a = 0; a < kGaussX.size(); ++a) {
        for (size_t b = 0; b < kGaussX.size(); ++b) {
          const double qx = kx + 0.5 * kGaussX[a], qy = ky + 0.5 * kGaussX[b];
          cell += 0.25 * kGaussW[a] * kGaussW[b] * std::pow(qx * qx + qy * qy, -0.5 * e);
        }
      }
      sum += cell - std::pow(static_cast<double>(kx * kx + ky * ky), -0.5 * e);
    }
  }
  return sum + std::numbers::pi * hurst / 6.0 * std::pow(kCells + 0.5, -e);
}

// Writes every post of z (the first stage).
void FbmBase(const SyntheticParams& p, float* z) {
  if (p.fbm_rms_m == 0.0) return;
  const int n = p.size;
  const int m = FftSize(n);
  const size_t mm = static_cast<size_t>(m);
  std::vector<std::complex<double>> spec(mm * mm);

  // shaped noise; every cell draws two normals, so the stream does not depend
  // on which cells are zeroed
  Rng rng(p.seed, kStreamFbm);
  const AliasTable alias(p.hurst);
  const double exponent = -(p.hurst + 1.0);  // S(w) = (|w|^2)^-(H + 1)
  for (int v = 0; v < m; ++v) {
    const double wv = (v <= m / 2 ? v : v - m) / static_cast<double>(m);  // cycles per post
    for (int u = 0; u < m; ++u) {
      const double wu = (u <= m / 2 ? u : u - m) / static_cast<double>(m);
      const double re = rng.Normal(), im = rng.Normal();
      const double w2 = wu * wu + wv * wv;
      const double power = w2 == 0.0 ? 0.0 : std::pow(w2, exponent) + alias(std::abs(wu), std::abs(wv));
      const double amp = std::sqrt(power);
      spec[static_cast<size_t>(v) * mm + static_cast<size_t>(u)] = {amp * re, amp * im};
    }
  }
  // the missing r^2 term as a random gradient, in field units per post
  const double gradient_sd = std::sqrt(2.0 * std::numbers::pi * std::numbers::pi *
                                       std::pow(m, 2.0 * p.hurst) * LowFrequencyDeficit(p.hurst));
  const double gx = gradient_sd * rng.Normal(), gy = gradient_sd * rng.Normal();

  // inverse transform along x for every row, then along y for the n columns
  // kept; unscaled, so that the field's units match the gradient's
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::Unscaled);
  std::vector<std::complex<double>> in(mm), out(mm);
  for (size_t v = 0; v < mm; ++v) {
    std::copy_n(spec.begin() + static_cast<std::ptrdiff_t>(v * mm), mm, in.begin());
    fft.inv(out.data(), in.data(), static_cast<Eigen::Index>(m));
    std::copy(out.begin(), out.end(), spec.begin() + static_cast<std::ptrdiff_t>(v * mm));
  }
  // columns are gathered kBlock at a time, so each row is read a cache line
  // at a time rather than one element per line
  constexpr int kBlock = 16;
  std::vector<std::complex<double>> block(static_cast<size_t>(kBlock) * mm);
  double sum = 0.0;
  for (int u0 = 0; u0 < n; u0 += kBlock) {
    const int nb = std::min(kBlock, n - u0);
    for (size_t v = 0; v < mm; ++v) {
      const std::complex<double>* row = &spec[v * mm + static_cast<size_t>(u0)];
      for (int b = 0; b < nb; ++b) block[static_cast<size_t>(b) * mm + v] = row[b];
    }
    for (int b = 0; b < nb; ++b) {
      fft.inv(out.data(), &block[static_cast<size_t>(b) * mm], static_cast<Eigen::Index>(m));
      const int i = u0 + b;
      for (int j = 0; j < n; ++j) {
        const double f = out[static_cast<size_t>(j)].real() + gx * (i - 0.5 * n) + gy * (j - 0.5 * n);
        z[static_cast<size_t>(j) * n + i] = static_cast<float>(f);
        sum += f;
      }
    }
  }
  spec = {};

  // zero mean, exact RMS over the kept grid
  const size_t posts = static_cast<size_t>(n) * n;
  const double mean = sum / static_cast<double>(posts);
  double sq = 0.0;
  for (size_t k = 0; k < posts; ++k) sq += (z[k] - mean) * (z[k] - mean);
  const double rms = std::sqrt(sq / static_cast<double>(posts));
  const double scale = rms > 0.0 ? p.fbm_rms_m / rms : 0.0;
  for (size_t k = 0; k < posts; ++k) z[k] = static_cast<float>((z[k] - mean) * scale);
}

// ---- lava-flow edge ----
//
// A straight flow front: z rises by h * (1 + tanh(d / l)) / 2 across the line,
// d the signed distance towards the flow. Its steepest slope, h / (2 l) at
// d = 0, is set to tan(edge slope).
void AddLavaFlow(const SyntheticParams& p, float* z) {
  if (!p.lava_flow) return;
  const double deg = std::numbers::pi / 180.0;
  const double nx = std::cos(p.lava_flow_azimuth_deg * deg);
  const double ny = std::sin(p.lava_flow_azimuth_deg * deg);
  const double x0 = p.lava_flow_x_fraction * Extent(p), y0 = p.lava_flow_y_fraction * Extent(p);
  const double h = p.lava_flow_height_m;
  const double l = h / (2.0 * std::tan(p.lava_flow_edge_slope_deg * deg));
  const int n = p.size;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double d = (i * p.spacing_m - x0) * nx + (j * p.spacing_m - y0) * ny;
      z[static_cast<size_t>(j) * n + i] += static_cast<float>(0.5 * h * (1.0 + std::tanh(d / l)));
    }
  }
}

// ---- craters ----

// Diameters from the cumulative size-frequency N(>= D) = c D^-b per m^2 (seed
// 001 eq. 3): over the terrain's area the number in [Dmin, Dmax] is Poisson
// with mean c A (Dmin^-b - Dmax^-b), each diameter drawn from the power law
// truncated to that range. Centres are uniform over the terrain. Class and
// shape ratios are drawn uniformly inside the class's Table 1 range.
//
// Order of formation: the class is the crater's degradation state, i.e. its
// age, so mature craters are laid down first, then young, then fresh (a fresh
// crater is never reshaped by a mature one); within a class, in the random
// order drawn.
std::vector<Crater> DrawCraters(const SyntheticParams& p) {
  Rng rng(p.seed, kStreamCraters);
  const double area = Extent(p) * Extent(p);
  const double b = p.crater_b;
  const double mu = p.crater_density_c * area *
                    (std::pow(p.crater_min_diameter_m, -b) - std::pow(p.crater_max_diameter_m, -b));
  const int64_t count = rng.Poisson(mu);
  const Rng::PowerLaw sizes(p.crater_min_diameter_m, p.crater_max_diameter_m, b);
  std::vector<Crater> craters;
  craters.reserve(static_cast<size_t>(count));
  for (int64_t k = 0; k < count; ++k) {
    Crater c;
    c.x = rng.Uniform(0.0, Extent(p));
    c.y = rng.Uniform(0.0, Extent(p));
    c.diameter = rng.Draw(sizes);
    const double u = rng.Uniform();
    c.cls = u < p.crater_fresh_fraction                             ? CraterClass::kFresh
            : u < p.crater_fresh_fraction + p.crater_young_fraction ? CraterClass::kYoung
                                                                    : CraterClass::kMature;
    const CraterShapeRange& s = kCraterShapes[static_cast<size_t>(c.cls)];
    c.depth = rng.Uniform(s.depth_ratio_min, s.depth_ratio_max) * c.diameter;
    c.rim_height = rng.Uniform(s.rim_ratio_min, s.rim_ratio_max) * c.diameter;
    craters.push_back(c);
  }
  auto age_rank = [](const Crater& c) {
    return c.cls == CraterClass::kMature ? 0 : c.cls == CraterClass::kYoung ? 1 : 2;
  };
  std::stable_sort(craters.begin(), craters.end(),
                   [&](const Crater& a, const Crater& c) { return age_rank(a) < age_rank(c); });
  return craters;
}

// Post index range [lo, hi] covering world [c - r, c + r], clipped to the grid.
struct PostRange {
  int lo, hi;
};
PostRange Posts(double c, double r, double spacing, int n) {
  const int lo = std::max(0, static_cast<int>(std::ceil((c - r) / spacing)));
  const int hi = std::min(n - 1, static_cast<int>(std::floor((c + r) / spacing)));
  return {lo, hi};
}

// Simple bowl crater (seed 001 section 5.1.1, Fig. 3), radius R = D / 2,
// relative to the pre-impact level z0(x, y):
//   r <= R:      z0 - H + (H + Hr) (r/R)^2   parabolic bowl, floor H below z0,
//                                            rim crest Hr above it at r = R;
//   R < r <= 2R: old surface + Hr ((R/r)^3 - 1/8) / (1 - 1/8)
//                ejecta flank: the r^-3 thickness decay of ejecta blankets
//                (McGetchin, Settle & Head 1973), shifted to reach 0 at 2R.
// z0 is the least-squares plane through the old surface inside the rim (the
// local mean level, tilted with the ground on a slope). Inside the rim the old
// relief is kept with weight (r/R)^4, so a new crater wipes out the older
// craters under its floor and blends into them at its rim ("every time when we
// add a new simple crater ... the relationship between the new crater and the
// existed craters should be judged and processed", section 5.1.2); outside the
// rim its ejecta is added on top of them.
void ApplyCrater(const Crater& c, double spacing, int n, float* z) {
  const double radius = 0.5 * c.diameter;
  const double outer = kEjectaExtentRadii * radius;
  const double fit_r = std::max(radius, 1.5 * spacing);  // a few posts even for tiny craters

  // local mean plane over posts within fit_r
  const PostRange fi = Posts(c.x, fit_r, spacing, n), fj = Posts(c.y, fit_r, spacing, n);
  double cnt = 0, sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, sxy = 0, sxz = 0, syz = 0;
  for (int j = fj.lo; j <= fj.hi; ++j) {
    const double dy = j * spacing - c.y;
    for (int i = fi.lo; i <= fi.hi; ++i) {
      const double dx = i * spacing - c.x;
      if (dx * dx + dy * dy > fit_r * fit_r) continue;
      const double h = z[static_cast<size_t>(j) * n + i];
      cnt += 1;
      sx += dx, sy += dy, sz += h;
      sxx += dx * dx, syy += dy * dy, sxy += dx * dy;
      sxz += dx * h, syz += dy * h;
    }
  }
  if (cnt == 0) return;  // cannot happen for a centre on the grid; kept as a guard
  const double mx = sx / cnt, my = sy / cnt, mz = sz / cnt;
  double gx = 0, gy = 0;
  if (cnt >= 6) {
    const double cxx = sxx - cnt * mx * mx, cyy = syy - cnt * my * my, cxy = sxy - cnt * mx * my;
    const double cxz = sxz - cnt * mx * mz, cyz = syz - cnt * my * mz;
    const double det = cxx * cyy - cxy * cxy;
    if (det > 1e-12 * (cxx * cyy)) {
      gx = (cxz * cyy - cyz * cxy) / det;
      gy = (cyz * cxx - cxz * cxy) / det;
    }
  }

  // profile
  const double tail = std::pow(1.0 / kEjectaExtentRadii, 3);
  const PostRange oi = Posts(c.x, outer, spacing, n), oj = Posts(c.y, outer, spacing, n);
  for (int j = oj.lo; j <= oj.hi; ++j) {
    const double dy = j * spacing - c.y;
    for (int i = oi.lo; i <= oi.hi; ++i) {
      const double dx = i * spacing - c.x;
      const double r2 = dx * dx + dy * dy;
      if (r2 > outer * outer) continue;
      float& h = z[static_cast<size_t>(j) * n + i];
      if (r2 <= radius * radius) {
        const double base = mz + gx * (dx - mx) + gy * (dy - my);
        const double t2 = r2 / (radius * radius);
        const double bowl = -c.depth + (c.depth + c.rim_height) * t2;
        const double keep = t2 * t2;  // (r/R)^4
        h = static_cast<float>(base + bowl + keep * (h - base));
      } else {
        const double s = radius / std::sqrt(r2);
        h = static_cast<float>(h + c.rim_height * (s * s * s - tail) / (1.0 - tail));
      }
    }
  }
}

// ---- rocks ----
//
// Table 2 counts per class, Poisson over the area. Inside a class heights
// follow a truncated power law, cumulative N(> h) ~ h^-q, with q taken from
// the table itself: between the class bounds of A the cumulative count falls
// from 104.1 to 4.1 per 100 m^2 (q = ln(104.1/4.1) / ln(250/60) = 2.27), for
// B from 4.1 to 0.6 (q = ln(4.1/0.6) / ln 2 = 2.77); class C continues B's
// slope up to rock_max_height_m. Centres are uniform over the terrain.
std::vector<Rock> DrawRocks(const SyntheticParams& p) {
  std::vector<Rock> rocks;
  if (!p.rocks) return rocks;
  Rng rng(p.seed, kStreamRocks);
  const double per_m2 = p.rock_density_scale * Extent(p) * Extent(p) / kRockAreaM2;
  const double n_a = kRockClassACount + kRockClassBCount + kRockClassCCount;  // N(> 60 mm)
  const double n_b = kRockClassBCount + kRockClassCCount;                     // N(> 250 mm)
  const double q_a = std::log(n_a / n_b) / std::log(kRockClassAMax / kRockClassAMin);
  const double q_b = std::log(n_b / kRockClassCCount) / std::log(kRockClassBMax / kRockClassAMax);
  struct Class {
    double lo, hi, count, q;
  };
  const std::array<Class, 3> classes = {{
      {kRockClassAMin, kRockClassAMax, kRockClassACount, q_a},
      {kRockClassAMax, kRockClassBMax, kRockClassBCount, q_b},
      {kRockClassBMax, p.rock_max_height_m, kRockClassCCount, q_b},
  }};
  // all counts first, so the list is allocated once (it can be ~0.5 GB)
  std::array<int64_t, 3> counts{};
  for (size_t c = 0; c < classes.size(); ++c) counts[c] = rng.Poisson(classes[c].count * per_m2);
  rocks.reserve(static_cast<size_t>(counts[0] + counts[1] + counts[2]));
  for (size_t c = 0; c < classes.size(); ++c) {
    const Class& k = classes[c];
    const Rng::PowerLaw heights(k.lo, k.hi, k.q);
    for (int64_t r = 0; r < counts[c]; ++r) {
      Rock rock;
      rock.x = rng.Uniform(0.0, Extent(p));
      rock.y = rng.Uniform(0.0, Extent(p));
      // a draw of exactly lo belongs to the class below (bounds are "lo < h")
      do {
        rock.height = rng.Draw(heights);
      } while (rock.height <= k.lo);
      rock.diameter = p.rock_diameter_to_height * rock.height;
      rocks.push_back(rock);
    }
  }
  return rocks;
}

// Each rock is a half-ellipsoid dome h sqrt(1 - (r/a)^2), a the footprint
// radius, resting on the terrain as it was before any rock. Where rocks
// overlap the heights take the highest dome (the union of the solids), so a
// small rock lying on a larger one does not pile up on it.
void AddRocks(const std::vector<Rock>& rocks, double spacing, int n, float* z) {
  if (rocks.empty()) return;
  std::vector<float> cover(static_cast<size_t>(n) * n, 0.0f);
  for (const Rock& rock : rocks) {
    const double a = 0.5 * rock.diameter;
    const PostRange ri = Posts(rock.x, a, spacing, n), rj = Posts(rock.y, a, spacing, n);
    for (int j = rj.lo; j <= rj.hi; ++j) {
      const double dy = j * spacing - rock.y;
      for (int i = ri.lo; i <= ri.hi; ++i) {
        const double dx = i * spacing - rock.x;
        const double t = 1.0 - (dx * dx + dy * dy) / (a * a);
        if (t <= 0.0) continue;
        float& c = cover[static_cast<size_t>(j) * n + i];
        c = std::max(c, static_cast<float>(rock.height * std::sqrt(t)));
      }
    }
  }
  for (size_t k = 0; k < cover.size(); ++k) z[k] += cover[k];
}

bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace

const char* CraterClassName(CraterClass c) {
  switch (c) {
    case CraterClass::kFresh: return "fresh";
    case CraterClass::kYoung: return "young";
    case CraterClass::kMature: return "mature";
  }
  return "unknown";
}

CraterShapeRange CraterShapeFor(CraterClass c) { return kCraterShapes[static_cast<size_t>(c)]; }

void ValidateSyntheticParams(const SyntheticParams& p) {
  SELENE_THROW_UNLESS(p.size >= 16 && p.size <= 8192, "synthetic terrain: size = {}: expected 16..8192 posts",
                      p.size);
  SELENE_THROW_UNLESS(std::isfinite(p.spacing_m) && p.spacing_m > 0.0,
                      "synthetic terrain: spacing_m = {}: expected a finite value > 0 m", p.spacing_m);
  SELENE_THROW_UNLESS(std::isfinite(p.hurst) && p.hurst > 0.0 && p.hurst < 1.0,
                      "synthetic terrain: hurst = {}: expected 0 < H < 1", p.hurst);
  SELENE_THROW_UNLESS(InRange(p.fbm_rms_m, 0.0, 1e4),
                      "synthetic terrain: fbm_rms_m = {}: expected 0..10000 m", p.fbm_rms_m);

  SELENE_THROW_UNLESS(InRange(p.crater_density_c, 0.0, 1e6),
                      "synthetic terrain: crater_density_c = {}: expected 0..1e6 craters (D >= 1 m) per m^2",
                      p.crater_density_c);
  SELENE_THROW_UNLESS(std::isfinite(p.crater_b) && p.crater_b > 0.0 && p.crater_b <= 4.0,
                      "synthetic terrain: crater_b = {}: expected 0 < b <= 4", p.crater_b);
  SELENE_THROW_UNLESS(std::isfinite(p.crater_min_diameter_m) && p.crater_min_diameter_m > 0.0,
                      "synthetic terrain: crater_min_diameter_m = {}: expected > 0 m",
                      p.crater_min_diameter_m);
  SELENE_THROW_UNLESS(
      std::isfinite(p.crater_max_diameter_m) && p.crater_max_diameter_m > p.crater_min_diameter_m &&
          p.crater_max_diameter_m <= 11000.0,
      "synthetic terrain: crater_max_diameter_m = {}: expected crater_min_diameter_m ({}) < D <= 11000 m "
      "(simple craters)",
      p.crater_max_diameter_m, p.crater_min_diameter_m);
  SELENE_THROW_UNLESS(InRange(p.crater_fresh_fraction, 0.0, 1.0),
                      "synthetic terrain: crater_fresh_fraction = {}: expected 0..1",
                      p.crater_fresh_fraction);
  SELENE_THROW_UNLESS(InRange(p.crater_young_fraction, 0.0, 1.0),
                      "synthetic terrain: crater_young_fraction = {}: expected 0..1",
                      p.crater_young_fraction);
  SELENE_THROW_UNLESS(InRange(p.crater_mature_fraction, 0.0, 1.0),
                      "synthetic terrain: crater_mature_fraction = {}: expected 0..1",
                      p.crater_mature_fraction);
  const double fractions = p.crater_fresh_fraction + p.crater_young_fraction + p.crater_mature_fraction;
  SELENE_THROW_UNLESS(std::abs(fractions - 1.0) <= 1e-6,
                      "synthetic terrain: crater_fresh_fraction + crater_young_fraction + "
                      "crater_mature_fraction = {}: expected 1",
                      fractions);

  SELENE_THROW_UNLESS(InRange(p.rock_density_scale, 0.0, 100.0),
                      "synthetic terrain: rock_density_scale = {}: expected 0..100", p.rock_density_scale);
  SELENE_THROW_UNLESS(std::isfinite(p.rock_max_height_m) && p.rock_max_height_m > kRockClassBMax &&
                          p.rock_max_height_m <= 10.0,
                      "synthetic terrain: rock_max_height_m = {}: expected 0.5 < h <= 10 m",
                      p.rock_max_height_m);
  SELENE_THROW_UNLESS(InRange(p.rock_diameter_to_height, 1.0, 10.0),
                      "synthetic terrain: rock_diameter_to_height = {}: expected 1..10",
                      p.rock_diameter_to_height);

  SELENE_THROW_UNLESS(InRange(p.lava_flow_height_m, 10.0, 20.0),
                      "synthetic terrain: lava_flow_height_m = {}: expected 10..20 m", p.lava_flow_height_m);
  SELENE_THROW_UNLESS(std::isfinite(p.lava_flow_edge_slope_deg) && p.lava_flow_edge_slope_deg > 0.0 &&
                          p.lava_flow_edge_slope_deg <= 80.0,
                      "synthetic terrain: lava_flow_edge_slope_deg = {}: expected 0 < slope <= 80 deg",
                      p.lava_flow_edge_slope_deg);
  SELENE_THROW_UNLESS(std::isfinite(p.lava_flow_azimuth_deg),
                      "synthetic terrain: lava_flow_azimuth_deg = {}: expected a finite angle in deg",
                      p.lava_flow_azimuth_deg);
  SELENE_THROW_UNLESS(InRange(p.lava_flow_x_fraction, 0.0, 1.0),
                      "synthetic terrain: lava_flow_x_fraction = {}: expected 0..1", p.lava_flow_x_fraction);
  SELENE_THROW_UNLESS(InRange(p.lava_flow_y_fraction, 0.0, 1.0),
                      "synthetic terrain: lava_flow_y_fraction = {}: expected 0..1", p.lava_flow_y_fraction);

  // memory guards on the expected list lengths
  const double area = Extent(p) * Extent(p);
  const double craters =
      p.crater_density_c * area *
      (std::pow(p.crater_min_diameter_m, -p.crater_b) - std::pow(p.crater_max_diameter_m, -p.crater_b));
  SELENE_THROW_UNLESS(craters <= kMaxExpectedCraters,
                      "synthetic terrain: crater_density_c = {} with crater_min_diameter_m = {} gives {:.3g} "
                      "craters on this terrain: expected at most {:.0e}",
                      p.crater_density_c, p.crater_min_diameter_m, craters, kMaxExpectedCraters);
  const double rocks = p.rocks ? p.rock_density_scale * area / kRockAreaM2 *
                                     (kRockClassACount + kRockClassBCount + kRockClassCCount)
                               : 0.0;
  SELENE_THROW_UNLESS(
      rocks <= kMaxExpectedRocks,
      "synthetic terrain: rock_density_scale = {} gives {:.3g} rocks on this terrain: expected "
      "at most {:.0e}",
      p.rock_density_scale, rocks, kMaxExpectedRocks);
}

SyntheticParams RoughGroundParams(int size) {
  SyntheticParams p;
  p.size = size;
  p.spacing_m = 0.5;
  p.seed = 3;
  p.fbm_rms_m = 0.3;
  p.crater_density_c = 0.01;
  p.crater_max_diameter_m = 10;
  return p;
}

SyntheticTerrain GenerateSynthetic(const SyntheticParams& p) {
  ValidateSyntheticParams(p);
  const int n = p.size;
  GridGeometry g;
  g.width = n;
  g.height = n;
  g.spacing_x = p.spacing_m;
  g.spacing_y = p.spacing_m;
  SyntheticTerrain out;
  out.grid = HeightGrid(g);
  float* z = out.grid.data();
  std::fill_n(z, out.grid.size(), 0.0f);
  std::fill_n(out.grid.flags_data(), out.grid.size(), static_cast<uint8_t>(kValid | kSynthetic));

  FbmBase(p, z);
  AddLavaFlow(p, z);

  out.craters = DrawCraters(p);
  for (const Crater& c : out.craters) ApplyCrater(c, p.spacing_m, n, z);

  out.rocks = DrawRocks(p);
  AddRocks(out.rocks, p.spacing_m, n, z);
  return out;
}

double CraterDepthFromDiameter(double diameter_m) {
  SELENE_THROW_UNLESS(std::isfinite(diameter_m) && diameter_m > 0.0 && diameter_m < 11000.0,
                      "CraterDepthFromDiameter: diameter {} m: expected 0 < D < 11000 m (seed 001 eq. 1)",
                      diameter_m);
  return 1000.0 * 0.196 * std::pow(diameter_m / 1000.0, 1.01);
}

double RimHeightFromDiameter(double diameter_m) {
  SELENE_THROW_UNLESS(std::isfinite(diameter_m) && diameter_m > 0.0 && diameter_m < 21000.0,
                      "RimHeightFromDiameter: diameter {} m: expected 0 < D < 21000 m (seed 001 eq. 2)",
                      diameter_m);
  return 1000.0 * 0.036 * std::pow(diameter_m / 1000.0, 1.014);
}

}  // namespace selene::terrain
