# Operator input and the operator console.
find_package(Boost 1.74 REQUIRED)  # Beast (WebSocket, HTTP) and Asio, header-only
add_library(selene_hmi
  src/console_messages.cc
  src/console_ros2.cc
  src/foxglove_protocol.cc
  src/foxglove_server.cc
  src/http_route.cc
  src/joystick.cc
)
add_library(selene::hmi ALIAS selene_hmi)
target_include_directories(selene_hmi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(selene_hmi
  PRIVATE selene::runtime
  PRIVATE yaml-cpp Boost::headers Threads::Threads nlohmann_json::nlohmann_json selene_warnings)

# batch compilation in the sanitizer presets (CMakeLists.txt)
selene_unity(selene_hmi)
