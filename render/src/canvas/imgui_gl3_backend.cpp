// Dear ImGui's OpenGL 3 backend, compiled here from Debian's shipped source (libimgui-dev's
// examples/backends/imgui_impl_opengl3.cpp, copied into the build tree at configure time) with a
// custom loader. Why not the one inside libimgui.a: its built-in loader dlopens libGL.so.1 and asks
// GLX for the entry points, which fails under OSMesa ("Failed to initialize OpenGL loader!").
// Here the same gl3w tables are filled from OSMesaGetProcAddress. The GL2 backend is not an option:
// it draws with 16-bit indices and no vertex offset, and crashes above 65 535 vertices per list.
//
// Third-party code: compiled without warnings (CMake sets -w on this file only).
// The order matters: the loader's declarations first, then the backend.
// clang-format off
#define IMGUI_IMPL_OPENGL_LOADER_CUSTOM
#define IMGL3W_IMPL
#include <imgui_impl_opengl3_loader.h>
#include "imgui_impl_opengl3.cpp"  // NOLINT: the backend's source, from the build tree
#include "gl_loader.h"
// clang-format on

namespace ratchet::render::detail {

bool load_gl(GlGetProc get_proc) {
  return imgl3wInit2(reinterpret_cast<GL3WGetProcAddressProc>(get_proc)) == GL3W_OK;
}

}  // namespace ratchet::render::detail
