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
  commands/run_frames.cpp
  commands/frame_layers.cpp
  commands/experiment.cpp
  commands/sweep.cpp
  commands/figures.cpp
  commands/render_run.cpp
  commands/inspect.cpp
  commands/tracked.cpp
  rundir/run_dir.cpp
  commands/bench_contacts.cpp
  commands/bench_step.cpp
  commands/prepared_state.cpp
  commands/bench_render.cpp
)
target_include_directories(ratchet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet PRIVATE ratchet_scene ratchet_sim ratchet_sim_voronoi CLI11::CLI11)
target_link_libraries(ratchet PRIVATE ratchet_render)  # `ratchet bench render`
target_link_libraries(ratchet PRIVATE OpenMP::OpenMP_CXX)  # `ratchet bench step`'s capacity probe
target_compile_definitions(ratchet PRIVATE RATCHET_VERSION="${PROJECT_VERSION}")
if(box2d_FOUND)
  target_link_libraries(ratchet PRIVATE box2d::box2d)
  target_compile_definitions(ratchet PRIVATE RATCHET_HAVE_BOX2D=1)
endif()

# `ratchet serve` (app/serve): the inspector in the browser. cpp-httplib 0.11 (Debian's
# libcpp-httplib-dev) serves it, libjpeg-turbo encodes its frames, and the page (app/serve/assets)
# is compiled in, so no request ever reads a file.
find_package(JPEG REQUIRED)
find_package(Threads REQUIRED)
find_library(RATCHET_HTTPLIB cpp-httplib REQUIRED)
set(_serve_assets
  ${CMAKE_CURRENT_SOURCE_DIR}/serve/assets/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/serve/assets/inspector.js
  ${CMAKE_CURRENT_SOURCE_DIR}/serve/assets/inspector.css)
list(JOIN _serve_assets "|" _serve_asset_list)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/serve_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/serve_assets.cpp -DASSETS=${_serve_asset_list}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/serve/embed_assets.cmake
  DEPENDS ${_serve_assets} ${CMAKE_CURRENT_SOURCE_DIR}/serve/embed_assets.cmake
  COMMENT "Embedding the inspector page"
  VERBATIM)
target_sources(ratchet PRIVATE
  commands/serve.cpp
  serve/server.cpp
  serve/exchange.cpp
  serve/request.cpp
  serve/inspector.cpp
  serve/source.cpp
  serve/jpeg.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/serve_assets.cpp)
target_link_libraries(ratchet PRIVATE JPEG::JPEG ${RATCHET_HTTPLIB} Threads::Threads)

# `ratchet bench accuracy` (issue 7): the study as a library, so that its test can run it in-process
# (atomic_file.cpp is compiled in too; in the executable its own copy is the one linked; the
# executable's prepared_state.cpp takes state_check.cpp from here).
add_library(ratchet_accuracy STATIC commands/accuracy/study.cpp commands/accuracy/report.cpp commands/state_check.cpp
            io/atomic_file.cpp)
target_include_directories(ratchet_accuracy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet_accuracy PUBLIC ratchet_scene ratchet_sim ratchet_sim_voronoi ratchet_render)
target_compile_definitions(ratchet_accuracy PRIVATE RATCHET_VERSION="${PROJECT_VERSION}")
target_sources(ratchet PRIVATE commands/bench_accuracy.cpp)
target_link_libraries(ratchet PRIVATE ratchet_accuracy)
