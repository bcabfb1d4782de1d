// Synthetic lunar terrain: a fractal (fBm) base, simple bowl craters, rocks
// and an optional lava-flow edge, after seed 001 ("Lunar rover virtual
// simulation", section 5): "first we use fractal technology to form the lunar
// base terrain and then we add craters and stones over it by making use of
// real statistical data".
//
// Frame (as the whole terrain module, see height_grid.h): world x east,
// y north, z up, metres. The grid is size x size posts, spacing_m apart, with
// post (0, 0) at world (0, 0); the terrain covers [0, L] x [0, L] with
// L = (size - 1) * spacing_m. Every post is valid and flagged
// kValid | kSynthetic. Crater and rock positions are world x, y in metres.
//
// Order of construction: fBm base -> lava-flow edge -> craters (oldest first)
// -> rocks. Each stage draws from its own random stream derived from `seed`,
// so switching one stage off leaves the others unchanged.
//
// Determinism: the same params (seed included) give a bit-identical result on
// the same build and platform. Random numbers come from std::mt19937_64 (whose
// output the C++ standard fixes) through distributions written here, not the
// standard library's, so the result does not depend on libstdc++ vs libc++;
// it does rely on the platform's libm (log, pow, exp, and sin/cos in the FFT)
// being the same.
//
// Cost (one thread): the fBm base is one complex FFT of the next
// 2^a 3^b 5^c size m >= size (16 bytes per cell, 1 GiB at 8192^2); rocks use
// a 4-byte-per-post scratch layer; craters and rocks touch only the posts they
// cover. The rock list holds every rock (32 bytes each, about 17 million for
// a default 8192^2 x 0.5 m terrain). Defaults at 1024^2 take ~0.2 s; at
// 8192^2 ~15 s and a peak of ~1.4 GB.
#pragma once

#include <cstdint>
#include <vector>

#include "selene/terrain/height_grid.h"

namespace selene::terrain {

// Degradation state of a simple crater (seed 001, Table 1). Fresh craters are
// the youngest; mature ones are old, infilled and shallow.
enum class CraterClass : uint8_t { kFresh, kYoung, kMature };

const char* CraterClassName(CraterClass c);

// Ranges of depth / diameter and rim height / diameter per class, seed 001
// Table 1 ("Shape of typical lunar craters").
struct CraterShapeRange {
  double depth_ratio_min, depth_ratio_max;
  double rim_ratio_min, rim_ratio_max;
};
CraterShapeRange CraterShapeFor(CraterClass c);

// Blocks per 100 m^2 at the Surveyor 3 landing site by height class, seed
// 001 Table 2 (the paper's "3~4" for the middle class taken as 3.5). The
// last class is open above; users cap it.
struct RockHeightClass {
  double min_height_m, max_height_m, per_100m2;
};
inline constexpr RockHeightClass kSurveyor3Rocks[3] = {
    {0.06, 0.25, 100.0}, {0.25, 0.50, 3.5}, {0.50, 1e9, 0.6}};

struct SyntheticParams {
  // Grid: size x size posts, square, 16..8192; spacing in metres, > 0.
  int size = 1024;
  double spacing_m = 0.5;
  uint64_t seed = 1;

  // fBm base. Hurst exponent H in (0, 1): the variogram
  // E[(z(r + dr) - z(r))^2] grows as |dr|^(2H); fractal dimension D = 3 - H
  // (seed 001, section 5). The law holds (in expectation) from one post to
  // about a quarter of the FFT size; a single terrain's measured slope
  // scatters about 2H, the more the larger H. fbm_rms_m >= 0 is the RMS
  // height of the base about its mean over the grid (exact for each terrain);
  // 0 gives a flat plain.
  double hurst = 0.8;
  double fbm_rms_m = 1.0;

  // Craters: cumulative size-frequency N(>= D) = c * D^-b craters per m^2,
  // D in metres (seed 001 eq. 3; b = 1.8 is the paper's typical lunar value).
  // c >= 0 is the number per m^2 of craters 1 m or larger; b in (0, 4].
  // Diameters are drawn in [min, max], 0 < min < max <= 11 km (simple
  // craters only, section 5.1.1). Class fractions are each in [0, 1] and sum
  // to 1. The defaults give a moderately cratered mare: about 2,300 craters of
  // 2..100 m on a 512 m x 512 m terrain, covering roughly a quarter of it.
  double crater_density_c = 0.03;
  double crater_b = 1.8;
  double crater_min_diameter_m = 2.0;
  double crater_max_diameter_m = 100.0;
  double crater_fresh_fraction = 0.1;
  double crater_young_fraction = 0.3;
  double crater_mature_fraction = 0.6;

  // Rocks: per 100 m^2, the Surveyor 3 block counts of seed 001 Table 2
  // (100 with 60 < h <= 250 mm, 3.5 with 250 < h <= 500 mm, 0.6 with
  // h > 500 mm) times rock_density_scale in [0, 100]. The tallest rocks are
  // rock_max_height_m in (0.5, 10]. A rock is a half-ellipsoid dome whose
  // diameter is rock_diameter_to_height in [1, 10] times its height, resting
  // on the cratered surface; where rocks overlap the grid takes the highest
  // dome, so a rock inside a larger one is listed but not seen.
  bool rocks = true;
  double rock_density_scale = 1.0;
  double rock_max_height_m = 2.0;
  double rock_diameter_to_height = 2.0;

  // Lava-flow edge (a Black Point flow analog): a plateau lava_flow_height_m
  // in [10, 20] above the plain on one side of a straight edge line. The line
  // passes through (x_fraction * L, y_fraction * L), fractions in [0, 1]; the
  // plateau lies in the direction lava_flow_azimuth_deg (from +x east,
  // counter-clockwise: 90 = the flow is north of the line). The edge is a tanh
  // ramp whose steepest slope is lava_flow_edge_slope_deg in (0, 80].
  bool lava_flow = false;
  double lava_flow_height_m = 15.0;
  double lava_flow_edge_slope_deg = 35.0;
  double lava_flow_azimuth_deg = 90.0;
  double lava_flow_x_fraction = 0.5;
  double lava_flow_y_fraction = 0.5;
};

// A simple bowl crater as placed. depth: floor below the pre-impact level
// (the local mean plane under the crater); rim_height: rim crest above it.
// All in metres; x, y world metres of the centre.
struct Crater {
  double x = 0, y = 0;
  double diameter = 0;  // rim crest to rim crest
  double depth = 0;
  double rim_height = 0;
  CraterClass cls = CraterClass::kMature;
};

// A rock as placed: centre x, y (world metres), footprint diameter and height
// above the terrain under it, metres. Rocks smaller than the post spacing are
// in this list but barely or not at all in the grid.
struct Rock {
  double x = 0, y = 0;
  double diameter = 0;
  double height = 0;
};

struct SyntheticTerrain {
  HeightGrid grid;
  std::vector<Crater> craters;  // in order of formation, oldest first
  std::vector<Rock> rocks;
};

// Throws selene::Error naming the first bad parameter and its expected range.
void ValidateSyntheticParams(const SyntheticParams& p);

// Validates p (throws as above) and builds the terrain.
SyntheticTerrain GenerateSynthetic(const SyntheticParams& p);

// Rough ground to drive the multibody rover over, size x size posts at
// 0.5 m: fBm of 0.3 m RMS, small craters (c = 0.01 per m^2, up to 10 m),
// seed 3, the default rocks. The step-halving test of the multibody rover
// and `selene bench rover` drive over it (each sets its rocks).
SyntheticParams RoughGroundParams(int size);

// Seed 001 eq. (1) and (2) (Pike's fresh simple-crater relations):
//   H  = 0.196 D^1.01  km, D < 11 km   (depth)
//   Hr = 0.036 D^1.014 km, D < 21 km   (rim height above the surrounding terrain)
// with D the rim-crest diameter in km. These take and return metres; they
// throw selene::Error for a diameter <= 0 or beyond the formula's range.
// GenerateSynthetic draws its shapes from Table 1 instead (CraterShapeFor).
double CraterDepthFromDiameter(double diameter_m);
double RimHeightFromDiameter(double diameter_m);

}  // namespace selene::terrain
