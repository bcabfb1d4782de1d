find_package(GTest REQUIRED)
include(GoogleTest)

# What every suite shares (tests/support): the paths of this checkout live
# in one generated file, so that no other test object depends on the folder
# and ccache reuses them across clones (CI builds a fresh clone).
configure_file(support/paths.cc.in ${CMAKE_CURRENT_BINARY_DIR}/paths.cc.in @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/paths.cc INPUT ${CMAKE_CURRENT_BINARY_DIR}/paths.cc.in)
add_library(selene_test_support STATIC support/support.cc support/scenario.cc ${CMAKE_CURRENT_BINARY_DIR}/paths.cc)
target_include_directories(selene_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(selene_test_support PUBLIC GTest::gtest PRIVATE selene_warnings)

# One test executable per module; test files mirror the module's sources.
# SERIAL: gtest patterns of tests that run alone (RUN_SERIAL), never beside
# another test: real-time end-to-end runs whose render threads (below the
# loop's priority) a neighbouring test would starve of CPU. LABELS: ctest
# labels beside the executable's own.
function(selene_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;SERIAL;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  selene_unity(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} selene_test_support GTest::gtest GTest::gtest_main
    selene_warnings)
  # labelled by executable: the tsan preset runs the threaded ones by label
  if(T_SERIAL)
    list(JOIN T_SERIAL ":" serial)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${serial}" TEST_LIST ${name}_PARALLEL
      PROPERTIES TIMEOUT 300 LABELS ${name})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${serial}"
      PROPERTIES TIMEOUT 600 LABELS ${name} RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS ${name})
  endif()
  if(T_LABELS)
    # a list cannot pass through gtest_discover_tests' PROPERTIES (it is
    # split on the way): set on the discovered tests, by their TEST_LIST
    # variables, from a file ctest reads after the discovery's own
    set(labels ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
    file(WRITE ${labels} "foreach(t IN LISTS ${name}_PARALLEL ${name}_TESTS)\n"
      "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${name};${T_LABELS}\")\nendforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels})
  endif()
endfunction()

selene_add_test(runtime_test
  SOURCES
    runtime/config_test.cc
    runtime/data_dir_test.cc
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
  SOURCES tools/cli_test.cc tools/fault_test.cc
  LIBS selene_session selene_io_msgs nlohmann_json::nlohmann_json
  SERIAL CliDrive.*:CliRender.RealTimeRunRendersOnItsOwnThread)
add_dependencies(tools_test selene)

selene_add_test(session_test
  SOURCES session/assets_test.cc session/command_source_test.cc session/command_ramp_test.cc
    support/scenario_test.cc
  LIBS selene_session nlohmann_json::nlohmann_json)

selene_add_test(report_test
  SOURCES report/json_file_test.cc
  LIBS selene_report)

selene_add_test(sweep_test
  SOURCES sweep/sweep_test.cc
  LIBS selene_sweep nlohmann_json::nlohmann_json)
add_dependencies(sweep_test selene)

# The suite is self-contained: a bare clone holds every data file it reads.
add_test(NAME self_contained_data
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/support/clone_check.sh ${PROJECT_SOURCE_DIR}
    $<TARGET_FILE:runtime_test> $<TARGET_FILE:terrain_test> $<TARGET_FILE:hmi_test>)
set_tests_properties(self_contained_data PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240)

# The README's and docs' runnable blocks, as written (tests/tools/docs_blocks_test.sh);
# labelled docs: the sanitizer presets leave it out (what it runs has its
# own tests there), so it runs once, against the Release build
add_test(NAME docs_blocks
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs_blocks_test.sh $<TARGET_FILE_DIR:selene> ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_blocks PROPERTIES LABELS docs TIMEOUT 900)

# An installed Selene on its own (tests/tools/install_test.sh): cmake
# --install into a temporary prefix, the binary run and its console served
# with the checkout hidden (a private mount namespace), the error without
# its data, and cpack's .deb (contents, Depends, its /usr run). Labelled
# install: the sanitizer presets leave it out (the package is the Release
# build's; what the binary does has its own tests there).
add_test(NAME install_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/install_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_package PROPERTIES LABELS install TIMEOUT 180)

# A sweep through a real single-node Slurm (munged, slurmctld and slurmd
# started in a private directory for the test, torn down after it); skipped
# (77) only where Slurm cannot run here.
add_test(NAME slurm_sweep
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/slurm_sweep_test.sh $<TARGET_FILE:selene> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240)

selene_add_test(terrain_test
  SOURCES
    terrain/deformation_layer_test.cc
    terrain/dem_test.cc
    terrain/refined_terrain_test.cc
    terrain/soil_map_test.cc
    terrain/synthetic_test.cc
    terrain/tile_cache_test.cc
  LIBS selene::terrain selene::runtime)
# the DemImport cases run `selene terrain import` under ulimits
add_dependencies(terrain_test selene)

selene_add_test(vehicle_test
  SOURCES
    vehicle/dc_motor_test.cc
    vehicle/drive_test.cc
    vehicle/steering_test.cc
    vehicle/suspension_test.cc
    vehicle/drive_power_test.cc
    vehicle/mission_step_test.cc
    vehicle/multibody_rover_test.cc
    vehicle/navigator_test.cc
    vehicle/power_test.cc
    vehicle/regolith_thermal_test.cc
    vehicle/rover_thermal_test.cc
    vehicle/predictor_test.cc
    vehicle/relay_link_test.cc
    vehicle/route_planner_test.cc
    vehicle/vehicle_description_test.cc
    vehicle/vehicle_fidelity_test.cc
    vehicle/velocity_controller_test.cc
    vehicle/sensors_test.cc
    vehicle/sight_test.cc
    vehicle/soil_contact_test.cc
    vehicle/soil_multipass_test.cc
    vehicle/stance_test.cc
  LIBS selene::vehicle)

selene_add_test(render_test
  SOURCES render/render_test.cc render/image_file_test.cc render/image_metrics_test.cc render/earth_disc_test.cc render/time_warp_test.cc
  LIBS selene::render opencv_core opencv_imgcodecs)
target_include_directories(render_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# each shipped scenario's mast view through the one scene path, and selene render's
selene_add_test(scene_test
  SOURCES render/scenario_scene_test.cc
  LIBS selene_session opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
target_include_directories(scene_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(scene_test selene)

find_package(Boost 1.74 REQUIRED)
selene_add_test(hmi_test
  SOURCES hmi/foxglove_protocol_test.cc hmi/foxglove_server_test.cc hmi/http_route_test.cc hmi/joystick_test.cc
  LIBS selene::hmi selene::runtime Boost::headers nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
target_include_directories(hmi_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

selene_add_test(io_test
  SOURCES io/can_test.cc io/cdr_test.cc io/dds_test.cc io/link_test.cc io/mcap_test.cc io/ros2_layout_test.cc io/telemetry_log_test.cc
  LIBS selene::io selene_io_msgs nlohmann_json::nlohmann_json)

# Interop with Fast DDS (ROS 2 Humble's default middleware): its types are
# generated by fastddsgen from Selene's own IDL. The same peer is the lockstep
# controller of interop/lockstep_test.cc.
find_package(fastrtps REQUIRED)
find_package(fastcdr REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(SELENE_FASTDDS_GEN ${CMAKE_CURRENT_BINARY_DIR}/fastdds_types)
add_custom_command(
  OUTPUT ${SELENE_FASTDDS_GEN}/ros2.cxx ${SELENE_FASTDDS_GEN}/ros2PubSubTypes.cxx
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SELENE_FASTDDS_GEN}
  COMMAND ${FASTDDSGEN} -d ${SELENE_FASTDDS_GEN} -replace ${PROJECT_SOURCE_DIR}/io/idl/ros2.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/io/idl/ros2.idl
  COMMENT "fastddsgen io/idl/ros2.idl")
add_executable(fastdds_interop_test interop/fastdds_peer_test.cc interop/lockstep_test.cc
  ${SELENE_FASTDDS_GEN}/ros2.cxx ${SELENE_FASTDDS_GEN}/ros2PubSubTypes.cxx)
target_include_directories(fastdds_interop_test PRIVATE ${SELENE_FASTDDS_GEN} ${CMAKE_CURRENT_SOURCE_DIR}/io)
target_link_libraries(fastdds_interop_test PRIVATE fastrtps fastcdr selene_test_support GTest::gtest
  GTest::gtest_main nlohmann_json::nlohmann_json)
add_dependencies(fastdds_interop_test selene)
# Debian's libfastrtps 2.9 frees its RTPSReader with a sized delete of the
# wrong size (inside the library, on DataReader deletion); AddressSanitizer
# would abort the peer there, so that one check is off for this test only.
# ThreadSanitizer leaves it out (the tsan test preset): Fast DDS 2.9 takes its
# timed mutexes with pthread_mutex_clocklock, which GCC 12's TSan does not
# intercept, so each of its unlocks reads as an unlock of an unlocked mutex.
gtest_discover_tests(fastdds_interop_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120
  ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0" LABELS fastdds_interop_test)

# SocketCAN end to end inside a user-mode-linux guest with vcan0
# (the flood comes from selene can flood linked lean: the guest loads it fast)
add_executable(can_flood_sender interop/can_flood_sender.cc)
target_link_libraries(can_flood_sender PRIVATE selene_can_command CLI11::CLI11 selene_warnings)
add_executable(vcan_test interop/vcan_test.cc)
target_link_libraries(vcan_test PRIVATE selene::io selene_test_support GTest::gtest GTest::gtest_main
  nlohmann_json::nlohmann_json)
add_dependencies(vcan_test selene can_flood_sender)
gtest_discover_tests(vcan_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 240)

# Network faults (tests/interop/netem_test.cc): DDS and the console across
# an impaired link between two network namespaces of the test's own
# (netem_link: TUN devices and a seeded forwarder, as this kernel has no
# netem qdisc), with a lean DDS peer on the far side. Labelled netfault:
# the sanitizer presets leave them out (they judge real-time behaviour
# against the watchdog's and the page's limits, which a build 2-15x slower
# cannot keep; the code they drive runs there in dds_test, hmi_test and
# tools_test). Skipped where namespaces or /dev/net/tun are not allowed.
add_executable(netem_link interop/netem_link.cc)
target_link_libraries(netem_link PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json selene_warnings)
add_executable(dds_fault_peer interop/dds_fault_peer.cc)
target_link_libraries(dds_fault_peer PRIVATE selene::io selene_io_msgs CLI11::CLI11 nlohmann_json::nlohmann_json
  selene_warnings)
selene_add_test(netem_test
  SOURCES interop/netem_test.cc
  LIBS selene::io nlohmann_json::nlohmann_json
  LABELS netfault)
add_dependencies(netem_test selene netem_link dds_fault_peer)

# The soak (hardening): `selene drive` in real time with a console client
# reconnecting, DDS telemetry and its recording on, watched from /proc for
# growth (Release only). SELENE_SOAK_S sets its length (120 s by default,
# for CI; a longer soak runs the binary directly, past ctest's limit). It
# runs beside other tests: it judges its own process's memory, descriptors
# and counters, and asserts deadline misses only under SELENE_SOAK_STRICT=1
# (run it alone for that).
selene_add_test(soak_test
  SOURCES tools/soak_test.cc
  LIBS selene_session nlohmann_json::nlohmann_json
  LABELS soak)
add_dependencies(soak_test selene)
