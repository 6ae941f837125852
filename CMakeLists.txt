# ADCS flight-software prototype: top-level build.
# Layout and conventions: docs/architecture.md. Build output lives under build/ only (CMakePresets.json).
cmake_minimum_required(VERSION 3.25)
project(adcs VERSION 0.1.0 LANGUAGES C CXX)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_BINARY_DIR)
  message(FATAL_ERROR "In-source builds are not allowed: use a preset (cmake --preset dev).")
endif()

option(ADCS_BUILD_TESTS "Build the unit and integration tests" ON)
option(ADCS_BUILD_SIM "Build the C++ plant simulator" ON)
option(ADCS_COVERAGE "Instrument for gcov coverage" OFF)
option(ADCS_COVERAGE_MCDC "Instrument with clang source-based coverage and MC/DC (clang >= 18)" OFF)
# libFuzzer targets (tests/fuzz, docs/fuzzing.md): clang only; the fuzz preset also instruments every library
# (ADCS_SANITIZE=fuzzer-no-link,address,undefined) so the fuzzer sees the coverage of the code under test.
option(ADCS_BUILD_FUZZ "Build the libFuzzer targets and their regression replays (clang)" OFF)
set(ADCS_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined (empty: none)")

# Numeric variants of the flight core; every fsw test is registered once per variant in this list.
set(ADCS_VARIANTS f64 f32 fix CACHE STRING "Numeric variants of the flight core to build")

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(AdcsOptions)
include(AdcsVariants)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen REQUIRED)
include(AdcsLcm)

if(ADCS_BUILD_TESTS)
  enable_testing()
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
endif()
if(ADCS_BUILD_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ADCS_BUILD_FUZZ needs clang (libFuzzer): use the fuzz preset (cmake --preset fuzz)")
  endif()
  enable_testing() # the regression replays (ctest -L fuzz)
endif()

add_subdirectory(lcmtypes)
add_subdirectory(fsw)
if(ADCS_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(ADCS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(ADCS_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
