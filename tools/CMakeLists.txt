# The application, as libraries (ARCHITECTURE.md, "Modules"): above the six
# modules, report <- session <- sweep, bench beside them, the command line
# on top. Each library's headers are included as "<library>/<file>.h" from
# this folder.

# `selene can flood` on its own, with only selene::io: the vcan test's
# user-mode-linux guest links it into a lean sender (tests/interop), since
# loading selene's ~150 shared libraries there takes seconds.
add_library(selene_can_command STATIC cli/can_command.cc)
target_include_directories(selene_can_command PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_can_command PUBLIC selene::io nlohmann_json::nlohmann_json PRIVATE selene_warnings)

# report.json, report.md and the plots; validation and loop summaries; the
# one checked, atomic writer of report files
add_library(selene_report STATIC
  report/assets_report.cc
  report/json_file.cc
  report/loop_summary.cc
  report/mission_report.cc
  report/plot.cc
  report/validation_report.cc
)
target_include_directories(selene_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_report
  PUBLIC selene::runtime selene::terrain selene::io nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs selene_warnings)
target_include_directories(selene_report SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
selene_unity(selene_report)

# a run: the scenario, the threads, the tick (latch -> advance -> publish),
# the command sources, telemetry out, the camera, the drive session, the pilot
add_library(selene_session STATIC
  session/command_ramp.cc
  session/command_source.cc
  session/drive_session.cc
  session/mission.cc
  session/assets.cc
  session/assets_run.cc
  session/pilot.cc
  session/run.cc
  session/run_render.cc
  session/scenario_schema.cc
)
target_include_directories(selene_session PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_session
  PUBLIC selene_report selene::runtime selene::terrain selene::vehicle selene::render selene::io selene::hmi
    nlohmann_json::nlohmann_json
  PRIVATE selene_warnings)
selene_unity(selene_session)

# parameter sweeps: the spec, statistics, process spawning, the local pool,
# Slurm, aggregation
add_library(selene_sweep STATIC
  sweep/sweep_command.cc
  sweep/sweep_plot.cc
  sweep/sweep_spec.cc
  sweep/sweep_stats.cc
)
target_include_directories(selene_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_sweep
  PUBLIC selene_session selene_report nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs selene_warnings)
target_include_directories(selene_sweep SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
selene_unity(selene_sweep)

# `selene bench ...`: loop, terrain, rover, render, predict, dds
add_library(selene_bench STATIC
  bench/bench_command.cc
  bench/bench_dds.cc
  bench/bench_predict.cc
  bench/bench_render.cc
  bench/bench_rover.cc
  bench/bench_terrain.cc
)
target_include_directories(selene_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_bench
  PUBLIC selene_report selene::runtime selene::terrain selene::vehicle selene::render selene::io
    nlohmann_json::nlohmann_json
  PRIVATE selene_io_msgs selene_warnings)  # the DDS peer of bench dds plays a ROS 2 node, as the tests' peers do
selene_unity(selene_bench)

# the commands that are more than flags: render, terrain, validate
add_library(selene_cli STATIC
  cli/render_command.cc
  cli/terrain_command.cc
  cli/validate_command.cc
)
target_include_directories(selene_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(selene_cli
  PUBLIC selene_session selene_report selene_can_command nlohmann_json::nlohmann_json
  PRIVATE selene_warnings)
selene_unity(selene_cli)

add_executable(selene selene_main.cc)
target_link_libraries(selene PRIVATE selene_cli selene_sweep selene_bench CLI11::CLI11 selene_warnings)
target_compile_definitions(selene PRIVATE SELENE_VERSION="${PROJECT_VERSION}")
