#include "selene/terrain/soil_map.h"

#include <filesystem>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/terrain/dem.h"
#include "support.h"

namespace selene::terrain {
namespace {

namespace fs = std::filesystem;
const fs::path kTable = fs::path(selene_test::SourceDir()) / "terrain_cache/soils/lunar.json";

TEST(SoilClasses, ShippedTableHoldsWongsLunarSoil) {
  const auto classes = LoadSoilClasses(kTable);
  ASSERT_GE(classes.size(), 3u);
  const SoilClass& s = classes[0];
  EXPECT_EQ(s.name, "regolith_nominal");
  // Wong, Theory of Ground Vehicles (lunar soil)
  EXPECT_DOUBLE_EQ(s.n, 1.0);
  EXPECT_DOUBLE_EQ(s.k_c, 1400.0);
  EXPECT_DOUBLE_EQ(s.k_phi, 820000.0);
  EXPECT_DOUBLE_EQ(s.cohesion, 170.0);
  EXPECT_NEAR(s.friction_angle, 35.0 * std::numbers::pi / 180, 1e-12);
  for (const auto& c : classes) EXPECT_FALSE(c.source.empty()) << c.name;
}

TEST(SoilClasses, BadTablesNameTheField) {
  const fs::path p = selene_test::TempPath("bad.json");
  std::ofstream(p) << R"({"format":"selene-soil-classes","version":1,"classes":[{"id":0,"name":"x","n":1,
    "k_c_N_per_m_n1":1,"k_phi_N_per_m_n2":1,"cohesion_Pa":1,"friction_angle_deg":95,"shear_modulus_m":0.01,
    "density_kg_m3":1500}]})";
  try {
    LoadSoilClasses(p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": class 0: 'friction_angle_deg' = 95 is out of range [0, 80]");
  }
  EXPECT_THROW(LoadSoilClasses(selene_test::TempPath("missing.json")), Error);
}

TEST(SoilMap, ClassesVaryInSpace) {
  const auto classes = LoadSoilClasses(kTable);
  GridGeometry g;
  g.width = 4;
  g.height = 2;
  g.spacing_x = g.spacing_y = 10;
  // south row 0 0 1 1, north row 2 2 2 2
  const SoilMap map(g, classes, {0, 0, 1, 1, 2, 2, 2, 2});
  EXPECT_EQ(map.IdAt(0, 0), 0);
  EXPECT_EQ(map.IdAt(26, 2), 1);
  EXPECT_EQ(map.IdAt(14, 9), 2);
  EXPECT_GT(map.At(14, 9).cohesion, map.At(26, 2).cohesion);
  EXPECT_EQ(map.IdAt(-100, 0), 0);  // outside: the default class
  EXPECT_THROW(SoilMap(g, classes, {0, 0, 7, 1, 2, 2, 2, 2}), Error);
}

TEST(SoilMap, UniformMapAnswersEverywhere) {
  const auto classes = LoadSoilClasses(kTable);
  const SoilMap map = SoilMap::Uniform(classes[1]);
  EXPECT_EQ(map.IdAt(1e6, -1e6), 1);
}

TEST(SoilMap, FromARasterOfClassIds) {
  const auto classes = LoadSoilClasses(kTable);
  GridGeometry g;
  g.width = 3;
  g.height = 2;
  g.spacing_x = g.spacing_y = 5;
  HeightGrid ids(g);
  const float v[2][3] = {{0, 1, 2}, {2, 2, 0}};  // j = 0 (south), j = 1
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) ids.Set(i, j, v[j][i]);
  const fs::path p = selene_test::TempPath("soil.tif");
  WriteGeoTiff(ids, "", p);
  const SoilMap map = LoadSoilMap(p, classes);
  EXPECT_EQ(map.IdAt(0, 0), 0);
  EXPECT_EQ(map.IdAt(5, 0), 1);
  EXPECT_EQ(map.IdAt(10, 0), 2);
  EXPECT_EQ(map.IdAt(0, 5), 2);
  EXPECT_EQ(map.IdAt(10, 5), 0);
  ids.Set(1, 1, 9);
  WriteGeoTiff(ids, "", p);
  try {
    LoadSoilMap(p, classes);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": pixel (col 1, row 0) holds class id 9, which the table lacks");
  }
}

}  // namespace
}  // namespace selene::terrain
