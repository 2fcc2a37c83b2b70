# ratchet_sim: the simulation library. No rendering, files or command line in here.
add_library(ratchet_sim
  src/geometry/polygon.cpp
  src/geometry/overlap.cpp
  src/geometry/overlap_avx512.cpp
  src/geometry/voronoi_stats.cpp
  src/geometry/pair_set.cpp
  src/world/scene_def.cpp
  src/world/neighbours.cpp
  src/world/step.cpp
  src/world/world.cpp
  src/world/checkpoint.cpp
  src/world/gear_arrays.cpp
  src/world/rotations.cpp
  src/frame/frame.cpp
  src/protocol/protocol.cpp
  src/measure/packing.cpp
)
target_include_directories(ratchet_sim PUBLIC include PRIVATE src)
target_link_libraries(ratchet_sim PUBLIC Eigen3::Eigen)
# The contact loop runs on all cores with OpenMP (required by the main build). The clang fuzz build
# has no OpenMP runtime: there the pragmas are ignored and the loops run serially, with the same
# results (the reductions have a fixed order either way).
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(ratchet_sim PRIVATE OpenMP::OpenMP_CXX)
endif()
# Checkpoints carry the version: trajectories are bitwise reproducible within one version only.
target_compile_definitions(ratchet_sim PRIVATE RATCHET_VERSION="${PROJECT_VERSION}")

# CGAL lives in as few translation units as possible (compile time, and -frounding-math which CGAL
# adds to everything that links it): the Voronoi generator and the strain set's Delaunay
# triangulation are their own small library.
add_library(ratchet_sim_voronoi src/geometry/voronoi.cpp src/measure/strain.cpp)
target_include_directories(ratchet_sim_voronoi PUBLIC include PRIVATE src)
target_link_libraries(ratchet_sim_voronoi PUBLIC ratchet_sim PRIVATE CGAL::CGAL)

# The AVX-512 overlap path is vectorised by hand and must match the scalar path bit for bit: no
# auto-vectorisation there (GCC 12 turns some two-component expressions into FMA-based vector code
# under an AVX-512 target, -ffp-contract=off notwithstanding).
set_source_files_properties(src/geometry/overlap_avx512.cpp PROPERTIES COMPILE_OPTIONS "-fno-tree-vectorize")
# The clipper's functions start on a 64-byte line, so that where the linker puts them does not move
# their loops across fetch and op-cache boundaries: with GCC's 16-byte default, the same code ran
# 5-10 % slower in `ratchet` than in a harness beside it (bench contacts' (a), the same code).
set_source_files_properties(src/geometry/overlap.cpp PROPERTIES COMPILE_OPTIONS "-falign-functions=64")
