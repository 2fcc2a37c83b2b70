# The `ratchet` executable: command line, files, terminals. The only place that knows about them.
add_executable(ratchet
  main.cpp
  io/atomic_file.cpp
  commands/sample.cpp
  commands/bench_contacts.cpp
)
target_include_directories(ratchet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratchet PRIVATE ratchet_sim ratchet_sim_voronoi CLI11::CLI11)
target_compile_definitions(ratchet PRIVATE RATCHET_VERSION="${PROJECT_VERSION}")
if(box2d_FOUND)
  target_link_libraries(ratchet PRIVATE box2d::box2d)
  target_compile_definitions(ratchet PRIVATE RATCHET_HAVE_BOX2D=1)
endif()
