// Soil classes in space: a raster of class ids over the terrain, and the
// parameters of each class (Bekker pressure-sinkage and Mohr-Coulomb shear,
// as the wheel-soil model reads them). World frame as the rest of the
// terrain module: x east, y north, metres.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "selene/terrain/height_grid.h"

namespace selene::terrain {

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
};

// Reads a class table (JSON, see terrain_cache/soils/lunar.json). Throws
// selene::Error naming the file, the class and the field.
std::vector<SoilClass> LoadSoilClasses(const std::filesystem::path& path);

class SoilMap {
 public:
  // Every cell of geometry holds ids[cell]; ids must name classes.
  SoilMap(const GridGeometry& geometry, std::vector<SoilClass> classes, std::vector<uint8_t> ids);
  // One class everywhere.
  static SoilMap Uniform(const SoilClass& soil);

  const GridGeometry& geometry() const { return geometry_; }
  const std::vector<SoilClass>& classes() const { return classes_; }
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
