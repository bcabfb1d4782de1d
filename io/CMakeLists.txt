find_package(CycloneDDS REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(ZLIB REQUIRED)

# The message types, compiled once by Cyclone's idlc into C (ros2.h,
# selene.h); tests that play a DDS peer link them too.
idlc_generate(TARGET selene_io_idl FILES idl/ros2.idl idl/selene.idl)
add_library(selene_io_msgs STATIC)
target_link_libraries(selene_io_msgs PRIVATE selene_io_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(selene_io_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

add_library(selene_io
  src/dds.cc
  src/dds_commands.cc
  src/dds_internal.cc
  src/dds_recorder.cc
  src/dds_telemetry.cc
  src/io_params.cc
  src/mcap.cc
  src/mcap_twist.cc
  src/can.cc
  src/can_flood.cc
  src/command_validation.cc
  src/socketcan.cc
  src/link.cc
  src/telemetry_log.cc
)
add_library(selene::io ALIAS selene_io)
target_include_directories(selene_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Cyclone stays private: no DDS type in a public header.
target_link_libraries(selene_io
  PUBLIC selene::runtime
  PRIVATE selene_io_msgs PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB selene_warnings)

# batch compilation in the sanitizer presets (CMakeLists.txt)
selene_unity(selene_io)
