# Tests mirror the source folders: sim/geometry/… test sim/src/geometry/…, app/ tests the CLI.
find_package(Catch2 2.13 REQUIRED)
include(Catch)

# The exact reference (CGAL's Epeck + Boolean set operations): the tests' only CGAL translation unit.
add_library(ratchet_exact_reference STATIC support/exact_overlap.cpp)
target_include_directories(ratchet_exact_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet_exact_reference PUBLIC ratchet_sim PRIVATE CGAL::CGAL)
if(RATCHET_SANITIZE)
  # CGAL's arrangement iterators downcast a base-class face to the derived type (UBSan's vptr check
  # stops there); that is CGAL's code, the rest of the sanitizer checks stay on.
  target_compile_options(ratchet_exact_reference PRIVATE -fno-sanitize=vptr)
endif()

add_executable(ratchet_tests
  sim/geometry/test_polygon.cpp
  sim/geometry/test_overlap.cpp
  sim/geometry/test_voronoi.cpp
  sim/contact/test_contact_law.cpp
  sim/core/test_math.cpp
  sim/world/test_spin_barrier.cpp
)
target_link_libraries(ratchet_tests PRIVATE ratchet_sim ratchet_sim_voronoi ratchet_exact_reference Catch2::Catch2WithMain)
target_include_directories(ratchet_tests PRIVATE ${CMAKE_SOURCE_DIR}/sim/src)  # the overlap paths, compared
# A discovered name that does not select its case (catch_discover_tests splits names at ';') would
# run no case and pass: every unit test fails instead when Catch says no case matched.
set(_one_case PROPERTIES FAIL_REGULAR_EXPRESSION "No test cases matched|No tests ran")
catch_discover_tests(ratchet_tests TEST_PREFIX "unit: " ${_one_case})

# The engine (sim/world): analytic cases, conservation, integrators, determinism, checkpoints.
add_executable(ratchet_world_tests
  sim/world/test_analytic.cpp
  sim/world/test_conservation.cpp
  sim/world/test_integrators.cpp
  sim/world/test_world.cpp
  sim/measure/test_measure.cpp
  sim/protocol/test_protocol.cpp
)
target_include_directories(ratchet_world_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet_world_tests PRIVATE ratchet_sim ratchet_sim_voronoi Catch2::Catch2WithMain)
catch_discover_tests(ratchet_world_tests TEST_PREFIX "unit: " ${_one_case})

# The renderer (render/): pixels of small known frames, PNG bytes, plots, sequences. No display.
add_executable(ratchet_render_tests
  render/test_canvas.cpp
  render/test_layers.cpp
  render/test_png.cpp
  render/test_plot.cpp
  render/test_sequence.cpp
)
target_include_directories(ratchet_render_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(ratchet_render_tests SYSTEM PRIVATE /usr/include/stb)  # stb_image, to decode PNGs
target_link_libraries(ratchet_render_tests PRIVATE ratchet_render ratchet_sim ratchet_sim_voronoi Catch2::Catch2WithMain)
catch_discover_tests(ratchet_render_tests TEST_PREFIX "unit: " ${_one_case})

# The app's own code: the scene-file loader and the shipped scenes.
add_executable(ratchet_app_tests app/test_scene_file.cpp)
target_link_libraries(ratchet_app_tests PRIVATE ratchet_scene Catch2::Catch2WithMain)
target_compile_definitions(ratchet_app_tests PRIVATE RATCHET_SCENES_DIR="${CMAKE_SOURCE_DIR}/assets/scenes")
catch_discover_tests(ratchet_app_tests TEST_PREFIX "unit: " ${_one_case})

# The command line, as a user calls it.
set(_cli ${CMAKE_CURRENT_SOURCE_DIR}/app/cli_checks.sh)
foreach(check sample_writes_polygons sample_statistics_beside_paper bad_usage_exits_2 version bench_contacts_prints_all bench_step_prints_all
              run_analytic_scenes run_bad_scene_exits_2 run_resume_identical run_numerical_failure_exits_1 run_threads_identical
              run_threads_beyond_cpus_warns run_simd_identical run_again_keeps_earlier)
  add_test(NAME "cli: ${check}" COMMAND bash ${_cli} ${check} $<TARGET_FILE:ratchet> ${CMAKE_CURRENT_BINARY_DIR}/cli_${check} ${CMAKE_SOURCE_DIR})
endforeach()

# The experiment (issue 4) on the small paper scene: stages, tables, tracking, resume, stage checkpoints.
set(_exp ${CMAKE_CURRENT_SOURCE_DIR}/app/experiment_checks.sh)
foreach(check experiment_stages_and_tables experiment_auto_tracked_slid experiment_choice_at_last_cycle
              experiment_resume_identical experiment_start_from_stage
              sweep_rates_and_restart figures_from_run_and_sweep
              render_sequence inspect_contacts run_writes_frames)
  add_test(NAME "cli: ${check}" COMMAND bash ${_exp} ${check} $<TARGET_FILE:ratchet> ${CMAKE_CURRENT_BINARY_DIR}/cli_${check} ${CMAKE_SOURCE_DIR})
endforeach()

# Every `build/app/ratchet` command of the README, in the README's order, on the 64-grain scene
# (issue 6, §4: none of them rots).
add_test(NAME "cli: readme_commands" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/readme_commands.sh $<TARGET_FILE:ratchet>
                                             ${CMAKE_CURRENT_BINARY_DIR}/cli_readme_commands ${CMAKE_SOURCE_DIR})

# The .clang-format stays applied (scripts/setup.sh test installs clang-format).
add_test(NAME "format: clang-format" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh ${CMAKE_SOURCE_DIR})

# The inspector in a real browser (issue 6): `ratchet serve` driven by headless Chromium through
# playwright-core (tests/browser; scripts/setup.sh installs both). Alone, so that its latency
# measurement does not share the cores with other tests.
add_test(NAME "browser: serve" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.sh $<TARGET_FILE:ratchet> ${CMAKE_SOURCE_DIR}
                                       ${CMAKE_CURRENT_BINARY_DIR}/browser_serve)
set_tests_properties("browser: serve" PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)

# libFuzzer needs clang: the fuzz target is a separate CMake build with clang++, driven from here.
if(RATCHET_FUZZ)
  find_program(RATCHET_CLANGXX NAMES clang++ clang++-14)
  if(RATCHET_CLANGXX)
    include(ExternalProject)
    ExternalProject_Add(ratchet_fuzz
      SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fuzz
      BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
      CMAKE_ARGS -DCMAKE_CXX_COMPILER=${RATCHET_CLANGXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
      CMAKE_GENERATOR ${CMAKE_GENERATOR}
      # The fuzzer and what it links, not the rest of sim/ (the Voronoi sample's CGAL translation
      # units take the most time to compile and the fuzzer does not use them).
      BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --target fuzz_overlap
      BUILD_ALWAYS ON
      INSTALL_COMMAND "")
    # A short, seeded, bounded run; README says how to run it longer. The committed inputs are
    # passed as -seed_inputs, not as a corpus directory, so the run writes nothing into the source
    # tree and starts from the same inputs every time.
    file(GLOB _fuzz_seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/*)
    list(JOIN _fuzz_seeds "," _fuzz_seed_list)
    add_test(NAME "fuzz: overlap vs exact kernel (bounded)"
      COMMAND ${CMAKE_BINARY_DIR}/fuzz/fuzz_overlap -seed=1 -runs=6000 -max_len=256
              -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz/ -seed_inputs=${_fuzz_seed_list})
  else()
    message(WARNING "clang++ not found: the overlap fuzzer is not built (apt-get install clang libclang-rt-14-dev)")
  endif()
endif()

# `ratchet bench accuracy` (issue 7): the study's helpers and a small, fast study on paper_small.toml
# in-process (test_accuracy.cpp), and the command as a user calls it (accuracy_checks.sh).
add_executable(ratchet_accuracy_tests app/test_accuracy.cpp)
target_link_libraries(ratchet_accuracy_tests PRIVATE ratchet_accuracy Catch2::Catch2WithMain)
target_compile_definitions(ratchet_accuracy_tests PRIVATE RATCHET_SCENES_DIR="${CMAKE_SOURCE_DIR}/assets/scenes"
                           RATCHET_ACCURACY_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/accuracy_study")
catch_discover_tests(ratchet_accuracy_tests TEST_PREFIX "unit: " ${_one_case})
set(_acc ${CMAKE_CURRENT_SOURCE_DIR}/app/accuracy_checks.sh)
foreach(check accuracy_writes_table_plot_recommendation accuracy_bad_usage_exits_2)
  add_test(NAME "cli: ${check}" COMMAND bash ${_acc} ${check} $<TARGET_FILE:ratchet> ${CMAKE_CURRENT_BINARY_DIR}/cli_${check} ${CMAKE_SOURCE_DIR})
endforeach()
