// The OpenGL 3 entry points of ImGui's backend, loaded from libOSMesa (imgui_gl3_backend.cpp).
#pragma once

namespace ratchet::render::detail {

using GlProc = void (*)();
using GlGetProc = GlProc (*)(const char* name);

/// Loads the backend's GL functions through `get_proc` (OSMesaGetProcAddress) and checks the
/// current context's version. Returns false when it is not OpenGL 3 or newer.
bool load_gl(GlGetProc get_proc);

}  // namespace ratchet::render::detail
