# libFuzzer targets (configure with the `fuzz` preset: clang 14, the
# libraries built with -fsanitize=fuzzer-no-link,address,undefined).
# Each target's seed corpus is tests/fuzz/corpus/<name>/ and its dictionary,
# where it has one, tests/fuzz/<name>.dict. ctest (label fuzz) runs each for
# SELENE_FUZZ_SECONDS over its seeds; a crash, leak, UB report, timeout or
# escaping exception fails the test, and the input is kept as
# build-fuzz/tests/fuzz/artifacts/<name>-crash-*.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SELENE_FUZZ needs clang (the `fuzz` preset); CMAKE_CXX_COMPILER is ${CMAKE_CXX_COMPILER_ID}")
endif()

set(SELENE_FUZZ_SECONDS 20 CACHE STRING "How long each fuzz smoke test runs (ctest -L fuzz)")

add_custom_target(selene_fuzzers)

function(selene_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS} selene_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(selene_fuzzers ${name})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  file(MAKE_DIRECTORY ${work} ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  set(args -max_total_time=${SELENE_FUZZ_SECONDS} -timeout=25 -rss_limit_mb=2560 -print_final_stats=1
    -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name}-)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
    list(APPEND args -dict=${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
  endif()
  # new inputs go to the build tree's corpus; the committed seeds are read only
  add_test(NAME ${name} COMMAND ${name} ${args} ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endfunction()

selene_add_fuzzer(can_fuzz SOURCES can_fuzz.cc LIBS selene::io)
selene_add_fuzzer(dds_command_fuzz SOURCES dds_command_fuzz.cc LIBS selene::io selene_io_msgs)
selene_add_fuzzer(scenario_fuzz
  SOURCES scenario_fuzz.cc ${PROJECT_SOURCE_DIR}/tools/session/scenario_schema.cc ${PROJECT_SOURCE_DIR}/tools/session/assets.cc
    ${PROJECT_SOURCE_DIR}/tools/report/mission_report.cc ${PROJECT_SOURCE_DIR}/tools/report/json_file.cc
    ${PROJECT_SOURCE_DIR}/render/src/render_params.cc ${PROJECT_SOURCE_DIR}/render/src/camera.cc
    ${PROJECT_SOURCE_DIR}/render/src/photometry.cc
  LIBS selene::runtime selene::vehicle selene::io nlohmann_json::nlohmann_json)
# the scenario schema without the GL renderer: render_params.cc adds the
# render keys and checks them with camera.cc's geometry and photometry.cc;
# mission_report.cc the report.reference keys (photometry.cc finds its
# default file in the build tree's share/selene, as the binary does)
target_include_directories(scenario_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/tools ${PROJECT_SOURCE_DIR}/render/include)
selene_add_fuzzer(vehicle_fuzz SOURCES vehicle_fuzz.cc LIBS selene::vehicle)
find_package(GDAL REQUIRED)
selene_add_fuzzer(dem_fuzz SOURCES dem_fuzz.cc LIBS selene::terrain selene::runtime GDAL::GDAL)
selene_add_fuzzer(ws_fuzz SOURCES ws_fuzz.cc LIBS selene::hmi selene::runtime)
selene_add_fuzzer(mcap_fuzz SOURCES mcap_fuzz.cc LIBS selene::io)
selene_add_fuzzer(cdr_fuzz SOURCES cdr_fuzz.cc LIBS selene::runtime selene_io_msgs)
find_package(Boost 1.74 REQUIRED)
selene_add_fuzzer(http_fuzz SOURCES http_fuzz.cc LIBS selene::hmi selene::runtime Boost::headers)
