cmake_minimum_required(VERSION 3.22)
project(vfas VERSION 0.1.0 LANGUAGES CXX)

# C++20, warnings on, Release unless told otherwise.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VFAS_BUILD_TESTS "Build the test suite" ON)
option(VFAS_BUILD_BENCH "Build the benchmarks" ON)
option(VFAS_WERROR "Treat warnings as errors" OFF)

set(VFAS_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor)
if(VFAS_WERROR)
  list(APPEND VFAS_WARNINGS -Werror)
endif()

# Where the shipped assets live, baked in so `vfas` finds them from any directory.
set(VFAS_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio video)
find_package(Bullet REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(assimp REQUIRED)

# One library per folder, its sources globbed from that folder; headers are included as
# "folder/file.h" from the project root.
function(vfas_library name)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  add_library(${name} ${_srcs})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${VFAS_WARNINGS})
  # the shipped assets (URDF, models) are found through the source tree
  target_compile_definitions(${name} PRIVATE VFAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

add_subdirectory(core)
add_subdirectory(planner)
add_subdirectory(twin)
add_subdirectory(hw)
add_subdirectory(humansim)
add_subdirectory(app)

if(VFAS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VFAS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
