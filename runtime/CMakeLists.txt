add_library(selene_runtime
  src/cdr.cc
  src/check.cc
  src/config.cc
  src/data_dir.cc
  src/ephemeris.cc
  src/fixed_rate_loop.cc
  src/latency_histogram.cc
  src/log.cc
  src/loop_clock.cc
  src/realtime.cc
  src/runtime_params.cc
  src/sim_time.cc
)
add_library(selene::runtime ALIAS selene_runtime)
target_include_directories(selene_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# fmt appears in public headers (check.h, log.h); yaml-cpp and spdlog do not.
target_link_libraries(selene_runtime
  PUBLIC fmt::fmt Threads::Threads
  PRIVATE yaml-cpp spdlog::spdlog selene_warnings)

# batch compilation in the sanitizer presets (CMakeLists.txt)
selene_unity(selene_runtime)
