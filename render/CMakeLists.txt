# ratchet_render: the off-screen renderer. Depends on sim's Frame (and the types it carries) only.
# OpenGL comes from OSMesa alone: linking libGL before libOSMesa gives black images, so libGL is
# never linked.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)  # Debian's libimgui-dev 1.86 (and libstb-dev)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

# ImGui's OpenGL 3 backend is compiled from the source Debian ships as an example (see
# src/canvas/imgui_gl3_backend.cpp for why), copied into the build tree, never into the checkout.
set(_backend_dir /usr/share/doc/libimgui-dev/examples/backends)
set(_backend_out ${CMAKE_CURRENT_BINARY_DIR}/imgui_backend)
file(MAKE_DIRECTORY ${_backend_out})
if(EXISTS ${_backend_dir}/imgui_impl_opengl3.cpp)
  configure_file(${_backend_dir}/imgui_impl_opengl3.cpp ${_backend_out}/imgui_impl_opengl3.cpp COPYONLY)
elseif(EXISTS ${_backend_dir}/imgui_impl_opengl3.cpp.gz)
  execute_process(COMMAND gzip -dc ${_backend_dir}/imgui_impl_opengl3.cpp.gz
                  OUTPUT_FILE ${_backend_out}/imgui_impl_opengl3.cpp RESULT_VARIABLE _gz)
  if(NOT _gz EQUAL 0)
    message(FATAL_ERROR "cannot decompress ${_backend_dir}/imgui_impl_opengl3.cpp.gz")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_backend_dir}/imgui_impl_opengl3.cpp.gz)
else()
  message(FATAL_ERROR "ImGui's OpenGL 3 backend source not found in ${_backend_dir} (apt-get install libimgui-dev)")
endif()

add_library(ratchet_render STATIC
  src/canvas/canvas.cpp
  src/canvas/fonts.cpp
  src/canvas/view.cpp
  src/canvas/colormap.cpp
  src/canvas/imgui_gl3_backend.cpp
  src/png/png.cpp
  src/layers/layers.cpp
  src/layers/panel.cpp
  src/plot/ticks.cpp
  src/plot/plot.cpp
  src/plot/plot_csv.cpp
  src/sequence/sequence.cpp
  src/sequence/mp4.cpp
  src/ui/inspector_panel.cpp
)
target_include_directories(ratchet_render PUBLIC include PRIVATE src)
target_include_directories(ratchet_render SYSTEM PRIVATE /usr/include/imgui/backends ${_backend_out})
target_link_libraries(ratchet_render
  PUBLIC ratchet_sim
  PRIVATE PkgConfig::OSMESA PkgConfig::IMGUI ZLIB::ZLIB Threads::Threads)
# Third-party source: no warnings from it (the project's -Werror stays on for everything else).
set_source_files_properties(src/canvas/imgui_gl3_backend.cpp PROPERTIES COMPILE_OPTIONS "-w")
# Debian's ImGui 1.86 GL loader fills `union GL3WProcs { ptr[53]; struct { 54 function pointers } }`
# from 54 names, so its last store indexes ptr[53]: still inside the union, but UBSan's bounds check
# stopped every sanitizer run that drew a frame (imgui_impl_opengl3_loader.h:751). That check
# alone is off for this file in the sanitizer build.
# And OSMesa's own allocations that it never frees are kept out of LeakSanitizer's report
# (canvas.cpp).
if(RATCHET_SANITIZE)
  set_property(SOURCE src/canvas/imgui_gl3_backend.cpp APPEND PROPERTY COMPILE_OPTIONS -fno-sanitize=bounds)
  target_compile_definitions(ratchet_render PRIVATE RATCHET_SANITIZE_BUILD=1)
endif()
