add_library(selene_vehicle
  src/dc_motor.cc
  src/drive_power.cc
  src/navigator.cc
  src/power.cc
  src/vehicle_description.cc
  src/velocity_controller.cc
  src/sensors.cc
  src/sight.cc
  src/traverse.cc
  src/mission_params.cc
)
add_library(selene::vehicle ALIAS selene_vehicle)
target_include_directories(selene_vehicle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(selene_vehicle
  PUBLIC selene::runtime selene::terrain
  PRIVATE selene_warnings)
