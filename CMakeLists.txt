# Ratchet: a 2D discrete-element tool for the cyclic deformation of polygonal packings.
cmake_minimum_required(VERSION 3.25)
project(ratchet VERSION 0.1.0 DESCRIPTION "Ratcheting of granular materials" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RATCHET_WERROR "Treat warnings as errors" ON)
option(RATCHET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RATCHET_FUZZ "Build the libFuzzer targets with clang (needs clang++ and libclang-rt-dev)" ON)
option(RATCHET_TESTS "Build the test suite" ON)

# Warnings and floating point: -ffp-contract=off keeps results bitwise reproducible (no FMA contraction
# that one compiler or flag set does and another does not).
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off)
# Eigen's explicit SSE for 2-vectors makes GCC 12 store two scalars and reload them as one vector
# (a failed store-to-load forward, ~15 cycles a vertex in the clipper). Scalar code is faster for
# 2D. It does not change alignment, so every translation unit agrees on the layout anyway.
add_compile_definitions(EIGEN_DONT_VECTORIZE)
if(RATCHET_WERROR)
  add_compile_options(-Werror)
endif()
if(RATCHET_SANITIZE)
  # GCC 12's -Wmaybe-uninitialized sees the sanitizers' instrumentation as reads of unset values
  # (false positives in CGAL's lazy kernel, tests/support/exact_overlap.cpp): a warning there, not
  # an error, in this build only.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
                      -Wno-error=maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)   # the contact loop on both cores
find_package(tomlplusplus 3.3 REQUIRED)  # scene files
find_package(box2d QUIET)  # optional: only `ratchet bench contacts` uses it, as a speed reference

add_subdirectory(sim)
add_subdirectory(render)  # the off-screen renderer (OSMesa + Dear ImGui + stb_image_write)
add_subdirectory(app)
if(RATCHET_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
