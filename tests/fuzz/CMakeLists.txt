# The libFuzzer build: configured with clang++ by tests/CMakeLists.txt (ExternalProject), or by hand:
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
cmake_minimum_required(VERSION 3.25)
project(ratchet_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# Warnings as errors, as the main build (clang 14 gives none on these sources).
add_compile_options(-Wall -Wextra -Wpedantic -Werror -ffp-contract=off -fsanitize=fuzzer-no-link,address,undefined
                    -fno-sanitize=vptr -fno-sanitize-recover=undefined)
add_compile_definitions(EIGEN_DONT_VECTORIZE)
add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
set(RATCHET_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_subdirectory(${RATCHET_ROOT}/sim sim)

add_library(exact_reference STATIC ${RATCHET_ROOT}/tests/support/exact_overlap.cpp)
target_include_directories(exact_reference PUBLIC ${RATCHET_ROOT}/tests)
target_link_libraries(exact_reference PUBLIC ratchet_sim PRIVATE CGAL::CGAL)

add_executable(fuzz_overlap fuzz_overlap.cpp)
target_link_libraries(fuzz_overlap PRIVATE ratchet_sim exact_reference)
target_include_directories(fuzz_overlap PRIVATE ${RATCHET_ROOT}/sim/src)  # overlap_wall_general
target_link_options(fuzz_overlap PRIVATE -fsanitize=fuzzer)
