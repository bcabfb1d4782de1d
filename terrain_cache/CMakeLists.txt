find_package(GDAL REQUIRED)

add_library(selene_terrain
  src/deformation_layer.cc
  src/dem.cc
  src/synthetic.cc
  src/synthetic_cache.cc
  src/refined_terrain.cc
  src/soil_map.cc
  src/terrain_maps.cc
  src/terrain_query.cc
  src/tile_cache.cc
)
add_library(selene::terrain ALIAS selene_terrain)
target_include_directories(selene_terrain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Eigen appears in public headers (query results); GDAL never does.
target_link_libraries(selene_terrain
  PUBLIC Eigen3::Eigen
  PRIVATE selene::runtime
  PRIVATE GDAL::GDAL nlohmann_json::nlohmann_json selene_warnings)

# batch compilation in the sanitizer presets (CMakeLists.txt)
selene_unity(selene_terrain)
