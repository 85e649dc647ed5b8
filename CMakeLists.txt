cmake_minimum_required(VERSION 3.18)
project(vitrify VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the packer's inner loops are 20-50x slower unoptimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VITRIFY_WERROR "Treat warnings in Vitrify's own code as errors" ON)
option(VITRIFY_BUILD_TESTS "Build the GoogleTest tier" ON)
option(VITRIFY_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
option(VITRIFY_BUILD_PYTHON "Build the pybind11 module into addon/vitrify" ON)

# Warnings apply to our targets only (third-party headers come in as SYSTEM).
add_library(vitrify_warnings INTERFACE)
target_compile_options(vitrify_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused
  -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${VITRIFY_WERROR}>:-Werror>)

if(VITRIFY_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(native)
