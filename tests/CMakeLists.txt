find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per module; test files mirror the module's sources.
function(selene_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main selene_warnings)
  target_compile_definitions(${name} PRIVATE
    SELENE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SELENE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

selene_add_test(runtime_test
  SOURCES
    runtime/config_test.cc
    runtime/ephemeris_test.cc
    runtime/fixed_rate_loop_test.cc
    runtime/handoff_test.cc
    runtime/latency_histogram_test.cc
    runtime/log_test.cc
    runtime/realtime_test.cc
    runtime/runtime_params_test.cc
    runtime/sim_time_test.cc
  LIBS selene::runtime)

selene_add_test(architecture_test
  SOURCES architecture/dependency_direction_test.cc
  LIBS selene::runtime)

selene_add_test(tools_test
  SOURCES tools/cli_test.cc
  LIBS selene_cli selene_io_msgs nlohmann_json::nlohmann_json)
add_dependencies(tools_test selene)
target_compile_definitions(tools_test PRIVATE SELENE_BINARY="$<TARGET_FILE:selene>")

selene_add_test(terrain_test
  SOURCES
    terrain/dem_test.cc
    terrain/refined_terrain_test.cc
    terrain/soil_map_test.cc
    terrain/synthetic_test.cc
    terrain/tile_cache_test.cc
  LIBS selene::terrain)

selene_add_test(vehicle_test
  SOURCES
    vehicle/dc_motor_test.cc
    vehicle/drive_power_test.cc
    vehicle/multibody_rover_test.cc
    vehicle/navigator_test.cc
    vehicle/power_test.cc
    vehicle/vehicle_description_test.cc
    vehicle/velocity_controller_test.cc
    vehicle/sensors_test.cc
    vehicle/sight_test.cc
    vehicle/soil_contact_test.cc
  LIBS selene::vehicle)

selene_add_test(io_test
  SOURCES io/dds_test.cc
  LIBS selene::io selene_io_msgs)
