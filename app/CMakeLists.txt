# The `ratchet` executable: command line, files, terminals. The only place that knows about them.

# Scene files (TOML) → SceneDef: a library of its own so that the tests can load scenes too.
add_library(ratchet_scene STATIC scene/scene_file.cpp)
target_include_directories(ratchet_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet_scene PUBLIC ratchet_sim ratchet_sim_voronoi CLI11::CLI11 tomlplusplus::tomlplusplus)

add_executable(ratchet
  main.cpp
  io/atomic_file.cpp
  commands/sample.cpp
  commands/run.cpp
  commands/experiment.cpp
  commands/sweep.cpp
  commands/figures.cpp
  commands/render_run.cpp
  commands/inspect.cpp
  rundir/run_dir.cpp
  commands/bench_contacts.cpp
  commands/bench_step.cpp
  commands/prepared_state.cpp
  commands/bench_render.cpp
)
target_include_directories(ratchet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet PRIVATE ratchet_scene ratchet_sim ratchet_sim_voronoi CLI11::CLI11)
target_link_libraries(ratchet PRIVATE ratchet_render)  # `ratchet bench render`
target_compile_definitions(ratchet PRIVATE RATCHET_VERSION="${PROJECT_VERSION}")
if(box2d_FOUND)
  target_link_libraries(ratchet PRIVATE box2d::box2d)
  target_compile_definitions(ratchet PRIVATE RATCHET_HAVE_BOX2D=1)
endif()
