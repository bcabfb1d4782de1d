// Detail on demand: where a DEM is coarser than the physics and the
// cameras need (the LSOS lunar DEM had ~40 m posts), a deterministic
// procedural refinement adds the missing scales on the fly.
//
//   height(x, y) = base(x, y) + w(x, y) * detail(x, y)
//
// base is a Catmull-Rom bicubic through the DEM's posts (level 0), so it
// passes through every post and its slope is continuous. detail is a global
// function of world position (no tile enters it, so there are no seams):
// fBm gradient noise from the DEM's own post spacing down to
// min_wavelength_m, small simple craters below the post spacing (size-
// frequency N = c D^-b, seed 001 section 5), and rocks at the Surveyor 3
// densities (seed 001 Table 2), each seeded per lattice cell from the seed.
// w fades smoothly to zero within clearance * spacing of every post, so
// the DEM's own heights stay exactly where it measured them. Points whose
// 4x4 base posts are not all valid answer "no data". Everything this adds
// is marked kSynthetic; enabled = false gives the plain bicubic DEM.
#pragma once

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "selene/terrain/height_grid.h"
#include "selene/terrain/terrain_query.h"

namespace selene::terrain {

struct RefinementParams {
  bool enabled = true;
  uint64_t seed = 1;
  double hurst = 0.8;               // of the added fBm
  double fbm_rms_m = 0.0;           // RMS of the finest-DEM-scale octave; 0: 2 % of the post spacing
  double min_wavelength_m = 0.05;   // smallest scale added
  double crater_density_c = 0.02;   // N(>=D) = c D^-b per m^2, D in m
  double crater_b = 1.8;
  double crater_min_diameter_m = 0.5;
  double rock_density_scale = 1.0;  // x Surveyor 3 counts
  double clearance = 0.05;          // fade radius around posts, in post spacings (< 0.5)
};

// Throws selene::Error naming the parameter.
void ValidateRefinementParams(const RefinementParams& p);

class RefinedTerrain {
 public:
  RefinedTerrain(TerrainQuery* base, const RefinementParams& params);

  const RefinementParams& params() const { return p_; }
  double source_spacing() const { return spacing_; }

  // Refined height; empty where the DEM has no data.
  std::optional<double> Height(double x, double y);
  // The bicubic base alone.
  std::optional<double> BaseHeight(double x, double y);
  // The procedural detail before the post fade (0 when disabled).
  double Detail(double x, double y) const;
  // Upward unit normal by central differences at a quarter of the smallest
  // detail wavelength.
  std::optional<Eigen::Vector3d> Normal(double x, double y);
  // A grid of refined heights at the given spacing around (cx, cy);
  // refined posts carry kValid | kSynthetic.
  HeightGrid Window(double cx, double cy, double half_x, double half_y, double spacing);

 private:
  double Fade(double x, double y) const;
  double Fbm(double x, double y) const;
  double Craters(double x, double y) const;
  double Rocks(double x, double y) const;

  TerrainQuery* base_;
  RefinementParams p_;
  GridGeometry g_;  // level 0
  double spacing_;
  double fbm_rms_;
  double noise_rms_;
  int octaves_;
};

}  // namespace selene::terrain
