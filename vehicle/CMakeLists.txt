find_package(PkgConfig REQUIRED)
# Double-precision Bullet (Debian's BulletConfig.cmake is broken; pkg-config
# gives the float64 build and its -DBT_USE_DOUBLE_PRECISION).
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)

add_library(selene_vehicle
  src/dc_motor.cc
  src/drive.cc
  src/steering.cc
  src/suspension.cc
  src/drive_power.cc
  src/navigator.cc
  src/power.cc
  src/regolith_thermal.cc
  src/rover_thermal.cc
  src/mission_thermal.cc
  src/predictor.cc
  src/vehicle_description.cc
  src/velocity_controller.cc
  src/sensors.cc
  src/relay_link.cc
  src/sight.cc
  src/stance.cc
  src/traverse.cc
  src/route_planner.cc
  src/mission_params.cc
  src/mission_series.cc
  src/mission_step.cc
  src/hazards.cc
  src/sky.cc
  src/multibody_rover.cc
  src/soil_contact.cc
  src/wheel_contact.cc
)
add_library(selene::vehicle ALIAS selene_vehicle)
target_include_directories(selene_vehicle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(selene_vehicle
  PUBLIC selene::runtime selene::terrain
  PRIVATE PkgConfig::BULLET64 selene_warnings)

# batch compilation in the sanitizer presets (CMakeLists.txt)
selene_unity(selene_vehicle)
