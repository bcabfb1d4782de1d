// Soil classes in space: a raster of class ids over the terrain, and the
// parameters of each class (Bekker pressure-sinkage and Mohr-Coulomb shear,
// as the wheel-soil model reads them). World frame as the rest of the
// terrain module: x east, y north, metres.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "selene/terrain/height_grid.h"

namespace selene::terrain {

// The spread of one soil parameter for Monte Carlo runs (seed 000 section
// III: "multiple simulations are used with parametric variations to
// generate a statistical measure").
struct SoilSpread {
  enum class Kind { kNone, kNormal, kLognormal, kUniform };
  Kind kind = Kind::kNone;
  // normal: standard deviation, lognormal: coefficient of variation (the
  // median stays the nominal value), uniform: half width; in the
  // parameter's own units (radians for the friction angle)
  double width = 0;
};

// The perturbable parameters, in the order they are drawn.
enum SoilParam { kSoilN, kSoilKc, kSoilKphi, kSoilCohesion, kSoilFrictionAngle, kSoilShearModulus, kSoilDensity,
                 kSoilParamCount };

struct SoilClass {
  int id = 0;
  std::string name;
  double n = 1.0;              // sinkage exponent
  double k_c = 0.0;            // cohesive modulus, N/m^(n+1)
  double k_phi = 0.0;          // frictional modulus, N/m^(n+2)
  double cohesion = 0.0;       // Pa
  double friction_angle = 0.0; // rad
  double shear_modulus = 0.0;  // Janosi shear deformation modulus K, m
  double density = 0.0;        // kg/m^3
  std::string source;          // where the values come from
  std::array<SoilSpread, kSoilParamCount> spread{};  // none unless the table gives one
};

// One seeded draw of every parameter with a spread (the others stay);
// draws are clamped to the table's valid ranges. The same seed and class
// give the same draw on every platform.
SoilClass PerturbSoilClass(const SoilClass& soil, uint64_t seed);

// Reads a class table (JSON, see terrain_cache/soils/lunar.json and
// reference_sets.json). A class may give "spread": {field: {"normal" |
// "lognormal" | "uniform": width}} for the fields below. Throws
// selene::Error naming the file, the class and the field.
std::vector<SoilClass> LoadSoilClasses(const std::filesystem::path& path);

// The class of that name; throws naming the classes there are.
const SoilClass& FindSoilClass(const std::vector<SoilClass>& classes, const std::string& name);

class SoilMap {
 public:
  // Every cell of geometry holds ids[cell]; ids must name classes.
  SoilMap(const GridGeometry& geometry, std::vector<SoilClass> classes, std::vector<uint8_t> ids);
  // One class everywhere.
  static SoilMap Uniform(const SoilClass& soil);

  const GridGeometry& geometry() const { return geometry_; }
  const std::vector<SoilClass>& classes() const { return classes_; }
  // The same map with every class drawn once from its spreads (seeded).
  SoilMap Perturbed(uint64_t seed) const;
  // The class at the nearest cell; outside the map, the map's default
  // class (the first one).
  const SoilClass& At(double x, double y) const;

  int IdAt(double x, double y) const { return At(x, y).id; }

 private:
  GridGeometry geometry_;
  std::vector<SoilClass> classes_;
  std::vector<uint8_t> ids_;
  std::vector<int16_t> index_of_id_;  // id -> position in classes_
};

// A soil map from a single-band raster of class ids (any GDAL format, same
// frame as the terrain). Throws naming the file and the first unknown id.
SoilMap LoadSoilMap(const std::filesystem::path& raster, std::vector<SoilClass> classes);

}  // namespace selene::terrain
