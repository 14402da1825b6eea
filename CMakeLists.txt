cmake_minimum_required(VERSION 3.25)
project(crosshatch VERSION 0.1.0 LANGUAGES CXX)

# Release unless told otherwise: this is a renderer people benchmark.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CROSSHATCH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CROSSHATCH_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(CROSSHATCH_BUILD_FUZZERS "Build the libFuzzer targets (clang; see the fuzz preset)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(glm REQUIRED)
find_package(Threads REQUIRED)

# Warnings and the determinism contract (DESIGN.md), as an INTERFACE target every
# project target links. No -ffast-math anywhere; no FMA contraction, so a*b+c rounds
# twice on every machine and the float and SIMD shader paths give the same bits.
# -fno-math-errno only lets sqrt/floor inline; it changes no result. (Do not add
# -fno-fast-math: it switches math-errno back on.)
# -Werror=double-promotion: `x * 0.5` would compute in double on the float path and
# in float on the SIMD path; write `0.5f`.
add_library(crosshatch_flags INTERFACE)
target_compile_options(crosshatch_flags INTERFACE
  -Wall -Wextra -Wshadow -Wdouble-promotion -Werror=double-promotion
  -Wno-psabi
  -ffp-contract=off -fno-math-errno
  $<$<CONFIG:Release>:-O3>)

add_subdirectory(rasterizer)
add_subdirectory(rasterizer/reference)
add_subdirectory(io)
add_subdirectory(npr)
add_subdirectory(apps)

if(CROSSHATCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CROSSHATCH_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(CROSSHATCH_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
