# `selene can flood` on its own, with only selene::io: the vcan test's
# user-mode-linux guest links it into a lean sender (tests/interop), since
# loading selene's ~150 shared libraries there takes seconds.
add_library(selene_can_command STATIC cli/can_command.cc)
target_include_directories(selene_can_command PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_can_command PUBLIC selene::io nlohmann_json::nlohmann_json PRIVATE selene_warnings)

# The command line as a library, so that tests can call the commands too.
add_library(selene_cli STATIC
  cli/bench_command.cc
  cli/bench_predict.cc
  cli/bench_render.cc
  cli/bench_rover.cc
  cli/bench_terrain.cc
  cli/drive_session.cc
  cli/loop_summary.cc
  cli/mission.cc
  cli/pilot.cc
  cli/plot.cc
  cli/render_command.cc
  cli/run_command.cc
  cli/run_render.cc
  cli/scenario_schema.cc
  cli/sweep_command.cc
  cli/sweep_plot.cc
  cli/sweep_spec.cc
  cli/sweep_stats.cc
  cli/mission_report.cc
  cli/terrain_command.cc
  cli/validate_command.cc
)
target_include_directories(selene_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# (only in the files that read it: see render/CMakeLists.txt)
set_property(SOURCE cli/bench_predict.cc cli/bench_render.cc cli/drive_session.cc cli/render_command.cc
  cli/run_render.cc cli/validate_command.cc APPEND PROPERTY COMPILE_DEFINITIONS
  SELENE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
selene_unity(selene_cli)
target_link_libraries(selene_cli
  PUBLIC selene::runtime selene::terrain selene::vehicle selene::render selene::io selene::hmi selene_can_command nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs selene_warnings)
target_include_directories(selene_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(selene selene_main.cc)
target_link_libraries(selene PRIVATE selene_cli CLI11::CLI11 selene_warnings)
target_compile_definitions(selene PRIVATE SELENE_VERSION="${PROJECT_VERSION}"
  SELENE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
