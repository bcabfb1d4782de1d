cmake_minimum_required(VERSION 3.25)
project(selene VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(SELENE_CCACHE ccache)
if(SELENE_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${SELENE_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SELENE_CCACHE})
endif()

option(SELENE_BUILD_TESTS "Build the test suite" ON)
option(SELENE_WERROR "Treat warnings as errors" OFF)
option(SELENE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset)" OFF)

# The executables land at the top of the build tree: build/selene is part of
# the command-line contract (ARCHITECTURE.md).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_library(selene_warnings INTERFACE)
target_compile_options(selene_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wcast-align
  $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual>)
if(SELENE_WERROR)
  target_compile_options(selene_warnings INTERFACE -Werror)
endif()

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

# Modules, left to right in ARCHITECTURE.md's picture. A module folder joins
# the build once it holds code.
foreach(module runtime terrain_cache vehicle render io hmi_bridge)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

add_subdirectory(tools)

if(SELENE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SELENE_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
