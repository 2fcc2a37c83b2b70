// Canvas: OSMesa context + Dear ImGui context + OpenGL 3 backend; primitives on the frame's draw
// list; read-back with glReadPixels.
//
// [SECTION] index
//   frame lock   ImGui's process-wide current context, serialised
//   context      construction, resize, destruction
//   frame        begin(), end()
//   primitives   lines, fills, text, clipping
#include <GL/osmesa.h>
#include <imgui.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <mutex>
#include <string>

#include "canvas_impl.h"
#include "gl_loader.h"

#if defined(RATCHET_SANITIZE_BUILD)
// OSMesa keeps a few hundred bytes a context that it never frees (allocated in
// OSMesaMakeCurrent). LeakSanitizer reported them at exit and so failed every sanitizer run that
// drew a frame. They are Mesa's, not ours: suppressed here (LeakSanitizer asks for this function).
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\n";
}
// Without the table of suppressions used, printed at exit: a command's stderr stays its one line.
extern "C" const char* __lsan_default_options() {
  return "print_suppressions=0";
}
#endif

namespace ratchet::render {

// [SECTION] frame lock
// Dear ImGui keeps its current context in a global (GImGui), and even its allocator touches it. A
// frame holds this lock from begin() to end(), so two canvases on two threads never interleave.
namespace {
std::mutex& imgui_mutex() {
  static std::mutex m;
  return m;
}
thread_local Canvas::Impl* t_frame_owner = nullptr;  // the canvas whose open frame holds the lock here

// The lock for creating or destroying a canvas — unless this thread already holds it through an
// open frame of another canvas; that canvas's GL and ImGui contexts are made current again after.
class SetupLock {
 public:
  SetupLock() {
    if (!t_frame_owner) lock_ = std::unique_lock<std::mutex>(imgui_mutex());
  }
  ~SetupLock() {
    if (Canvas::Impl* m = t_frame_owner) {
      OSMesaMakeCurrent(m->gl, m->color_buffer.data(), GL_UNSIGNED_BYTE, m->width, m->height);
      ImGui::SetCurrentContext(m->imgui);
    }
  }
  SetupLock(const SetupLock&) = delete;
  SetupLock& operator=(const SetupLock&) = delete;

 private:
  std::unique_lock<std::mutex> lock_;
};

void check_size(int width, int height) {
  if (width < 1 || height < 1 || width > Canvas::kMaxSide || height > Canvas::kMaxSide)
    throw RenderError("canvas size " + std::to_string(width) + " x " + std::to_string(height) +
                      " is out of range: each side must be 1.." + std::to_string(Canvas::kMaxSide) +
                      " pixels");
}

detail::GlProc osmesa_proc(const char* name) {
  return OSMesaGetProcAddress(name);
}

ImU32 pack(Color c) {
  return IM_COL32(c.r, c.g, c.b, c.a);
}
ImVec2 im(PixelPos p) {
  return ImVec2(static_cast<float>(p.x), static_cast<float>(p.y));
}
}  // namespace

void Canvas::Impl::make_current() {
  if (!OSMesaMakeCurrent(gl, color_buffer.data(), GL_UNSIGNED_BYTE, width, height))
    throw RenderError("OSMesa: cannot make the context current at " + std::to_string(width) + " x " +
                      std::to_string(height) + " pixels");
}

// [SECTION] context
Canvas::Canvas(int width, int height, Theme theme) : impl_(std::make_unique<Impl>()) {
  check_size(width, height);
  Impl& m = *impl_;
  m.width = width, m.height = height, m.theme = theme;
  SetupLock lock;
  // OpenGL 3.3 core: what ImGui's GL3 backend needs (Mesa's llvmpipe gives 4.5). No depth or
  // stencil buffer: 2D draw lists need neither.
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  m.gl = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!m.gl)
    throw RenderError("OSMesa: cannot create an OpenGL 3.3 core context (libOSMesa from Mesa is required)");
  m.color_buffer.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  try {
    m.make_current();
    if (!detail::load_gl(osmesa_proc)) throw RenderError("OSMesa: the context is not OpenGL 3 or newer");
  } catch (...) {
    OSMesaDestroyContext(m.gl);
    throw;
  }

  ImGuiContext* previous = ImGui::GetCurrentContext();
  m.imgui = ImGui::CreateContext();
  ImGui::SetCurrentContext(m.imgui);
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no imgui.ini, no log file: nothing is written behind our back
  io.LogFilename = nullptr;
  io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
  io.DeltaTime = 1.0f / 60.0f;
  ImGuiStyle& style = ImGui::GetStyle();
  style.AntiAliasedLines = true;
  style.AntiAliasedLinesUseTex = true;
  style.AntiAliasedFill = true;
  style.CircleTessellationMaxError = 0.2f;  // rounder small circles than the default 0.3 px
  m.fonts = add_fonts(*io.Fonts, m.truetype);
  m.backend_ready = ImGui_ImplOpenGL3_Init("#version 330");
  if (!m.backend_ready) {
    ImGui::DestroyContext(m.imgui);
    ImGui::SetCurrentContext(previous);
    OSMesaDestroyContext(m.gl);
    throw RenderError("ImGui: the OpenGL 3 backend failed to initialise on OSMesa");
  }
  // The font atlas is rasterised now, once, rather than in the first frame.
  unsigned char* pixels = nullptr;
  int tw = 0, th = 0;
  io.Fonts->GetTexDataAsRGBA32(&pixels, &tw, &th);
  ImGui::SetCurrentContext(previous);
}

Canvas::~Canvas() {
  Impl& m = *impl_;
  if (t_frame_owner == &m) {  // destroyed with its frame open (an exception while drawing)
    t_frame_owner = nullptr;
    m.frame.unlock();
  }
  SetupLock lock;
  ImGuiContext* previous = ImGui::GetCurrentContext();
  ImGui::SetCurrentContext(m.imgui);
  if (OSMesaMakeCurrent(m.gl, m.color_buffer.data(), GL_UNSIGNED_BYTE, m.width, m.height))
    ImGui_ImplOpenGL3_Shutdown();
  ImGui::DestroyContext(m.imgui);
  ImGui::SetCurrentContext(previous == m.imgui ? nullptr : previous);
  OSMesaDestroyContext(m.gl);
}

int Canvas::width() const {
  return impl_->width;
}
int Canvas::height() const {
  return impl_->height;
}
Theme Canvas::theme() const {
  return impl_->theme;
}
void Canvas::set_theme(Theme theme) {
  impl_->theme = theme;
}
bool Canvas::has_truetype_font() const {
  return impl_->truetype;
}
bool Canvas::in_frame() const {
  return impl_->draw != nullptr;
}
Canvas::FrameStats Canvas::last_frame_stats() const {
  return impl_->stats;
}

void Canvas::set_pointer(const Pointer& pointer) {
  impl_->pointer = pointer;
}

void Canvas::resize(int width, int height) {
  check_size(width, height);
  if (in_frame()) throw std::logic_error("Canvas::resize during a frame");
  impl_->width = width, impl_->height = height;
  impl_->color_buffer.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4, 0);
}

// [SECTION] frame
void Canvas::begin() {
  Impl& m = *impl_;
  if (t_frame_owner) throw std::logic_error("Canvas::begin: a frame is already open on this thread");
  m.frame = std::unique_lock<std::mutex>(imgui_mutex());
  t_frame_owner = &m;
  try {
    m.make_current();
    ImGui::SetCurrentContext(m.imgui);
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(m.width), static_cast<float>(m.height));
    if (m.pointer) {  // Dear ImGui 1.86: the input state is set directly (no AddMousePosEvent)
      const Pointer& p = *m.pointer;
      io.MousePos = ImVec2(static_cast<float>(std::clamp(p.pos.x, -1e30, 1e30)),
                           static_cast<float>(std::clamp(p.pos.y, -1e30, 1e30)));
      io.MouseDown[0] = p.down;
      io.MouseWheel = static_cast<float>(p.wheel);
      io.DeltaTime = static_cast<float>(std::clamp(p.dt, 1e-4, 1.0));
      m.pointer.reset();
    }
    ImGui_ImplOpenGL3_NewFrame();
    ImGui::NewFrame();
    m.draw = ImGui::GetBackgroundDrawList();
  } catch (...) {
    t_frame_owner = nullptr;
    m.frame.unlock();
    throw;
  }
}

Image Canvas::end() {
  Image out;
  end(out);
  return out;
}

void Canvas::end(Image& out) {
  Impl& m = *impl_;
  if (!m.draw) throw std::logic_error("Canvas::end without begin");
  ImGui::SetCurrentContext(m.imgui);
  ImGui::Render();
  m.draw = nullptr;
  const Color bg = colors().background;
  glViewport(0, 0, m.width, m.height);
  glClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  m.stats = {ImGui::GetDrawData()->TotalVtxCount, ImGui::GetDrawData()->TotalIdxCount / 3};
  out.width = m.width, out.height = m.height;
  const std::size_t row = static_cast<std::size_t>(m.width) * 4;
  out.rgba.resize(row * static_cast<std::size_t>(m.height));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, m.width, m.height, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
  const GLenum err = glGetError();
  t_frame_owner = nullptr;
  m.frame.unlock();
  if (err != GL_NO_ERROR) throw RenderError("OpenGL error " + std::to_string(err) + " while rendering");
  // OpenGL's first row is the bottom one.
  std::vector<std::uint8_t> tmp(row);
  for (int y = 0; y < m.height / 2; ++y) {
    std::uint8_t* a = out.rgba.data() + static_cast<std::size_t>(y) * row;
    std::uint8_t* b = out.rgba.data() + static_cast<std::size_t>(m.height - 1 - y) * row;
    std::memcpy(tmp.data(), a, row);
    std::memcpy(a, b, row);
    std::memcpy(b, tmp.data(), row);
  }
}

// [SECTION] primitives
namespace {
ImDrawList& list(const Canvas::Impl& m) {
  if (!m.draw) throw std::logic_error("Canvas: drawing outside begin()/end()");
  return *m.draw;
}
}  // namespace

// Widths of a pixel or more are rounded to whole pixels: ImGui then draws an anti-aliased line as
// one textured quad per segment (its baked line texture) instead of three untextured ones — a third
// of the triangles for llvmpipe to set up, which is where a frame's time goes. Thinner lines keep
// their fractional width.
static float line_width(double width) {
  return static_cast<float>(width >= 1.0 ? std::round(width) : width);
}

void Canvas::line(PixelPos a, PixelPos b, Color c, double width) {
  list(*impl_).AddLine(im(a), im(b), pack(c), line_width(width));
}

void Canvas::polyline(std::span<const PixelPos> points, Color c, double width, bool closed) {
  ImDrawList& dl = list(*impl_);
  std::vector<ImVec2>& s = impl_->scratch;
  s.clear();
  for (const PixelPos& p : points) s.push_back(im(p));
  dl.AddPolyline(s.data(), static_cast<int>(s.size()), pack(c),
                 closed ? ImDrawFlags_Closed : ImDrawFlags_None, line_width(width));
}

void Canvas::fill_convex(std::span<const PixelPos> points, Color c) {
  ImDrawList& dl = list(*impl_);
  // ImGui's anti-aliasing fringe assumes clockwise order on screen (y down): shoelace sum > 0.
  double twice_area = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const PixelPos& p = points[k];
    const PixelPos& q = points[(k + 1) % points.size()];
    twice_area += p.x * q.y - q.x * p.y;
  }
  std::vector<ImVec2>& s = impl_->scratch;
  s.clear();
  for (const PixelPos& p : points) s.push_back(im(p));
  if (twice_area < 0.0) std::reverse(s.begin(), s.end());
  dl.AddConvexPolyFilled(s.data(), static_cast<int>(s.size()), pack(c));
}

void Canvas::fill_triangle(PixelPos a, PixelPos b, PixelPos c, Color col) {
  const PixelPos p[3] = {a, b, c};
  fill_convex(p, col);
}

void Canvas::fill_rect(const PixelRect& r, Color c) {
  list(*impl_).AddRectFilled(ImVec2(static_cast<float>(r.x0), static_cast<float>(r.y0)),
                             ImVec2(static_cast<float>(r.x1), static_cast<float>(r.y1)), pack(c));
}

void Canvas::fill_rect_gradient(const PixelRect& r, Color top, Color bottom) {
  list(*impl_).AddRectFilledMultiColor(ImVec2(static_cast<float>(r.x0), static_cast<float>(r.y0)),
                                       ImVec2(static_cast<float>(r.x1), static_cast<float>(r.y1)), pack(top),
                                       pack(top), pack(bottom), pack(bottom));
}

void Canvas::rect(const PixelRect& r, Color c, double width) {
  list(*impl_).AddRect(ImVec2(static_cast<float>(r.x0), static_cast<float>(r.y0)),
                       ImVec2(static_cast<float>(r.x1), static_cast<float>(r.y1)), pack(c), 0.0f,
                       ImDrawFlags_None, line_width(width));
}

void Canvas::fill_circle(PixelPos centre, double radius, Color c) {
  list(*impl_).AddCircleFilled(im(centre), static_cast<float>(radius), pack(c));
}

void Canvas::circle(PixelPos centre, double radius, Color c, double width) {
  list(*impl_).AddCircle(im(centre), static_cast<float>(radius), pack(c), 0, line_width(width));
}

PixelPos Canvas::text_size(std::string_view utf8, double size) const {
  const BakedFont& f = pick_font(impl_->fonts, size);
  const ImVec2 s =
      f.font->CalcTextSizeA(static_cast<float>(size), FLT_MAX, 0.0f, utf8.data(), utf8.data() + utf8.size());
  return {s.x, s.y};
}

void Canvas::text(PixelPos at, std::string_view utf8, Color c, double size, Align h, Align v, double angle) {
  ImDrawList& dl = list(*impl_);
  if (utf8.empty()) return;
  const BakedFont& f = pick_font(impl_->fonts, size);
  const PixelPos s = text_size(utf8, size);
  const auto offset = [](Align a, double extent) {
    return a == Align::kStart ? 0.0 : a == Align::kCenter ? -extent / 2 : -extent;
  };
  const PixelPos origin{at.x + offset(h, s.x), at.y + offset(v, s.y)};
  if (angle == 0.0) {
    dl.AddText(f.font, static_cast<float>(size), im(origin), pack(c), utf8.data(), utf8.data() + utf8.size());
    return;
  }
  // ImGui culls glyphs against the clip rectangle before we turn them: lay the text out unclipped.
  dl.PushClipRect(ImVec2(-1e6f, -1e6f), ImVec2(1e6f, 1e6f), false);
  const int first = dl.VtxBuffer.Size;
  dl.AddText(f.font, static_cast<float>(size), im(origin), pack(c), utf8.data(), utf8.data() + utf8.size());
  dl.PopClipRect();
  // Turn the glyph quads about the anchor (counter-clockwise on screen, y down).
  const float cs = static_cast<float>(std::cos(angle)), sn = static_cast<float>(std::sin(angle));
  const ImVec2 o = im(at);
  for (int k = first; k < dl.VtxBuffer.Size; ++k) {
    ImVec2& p = dl.VtxBuffer[k].pos;
    const float dx = p.x - o.x, dy = p.y - o.y;
    p = ImVec2(o.x + dx * cs + dy * sn, o.y - dx * sn + dy * cs);
  }
}

void Canvas::push_clip(const PixelRect& r) {
  list(*impl_).PushClipRect(ImVec2(static_cast<float>(r.x0), static_cast<float>(r.y0)),
                            ImVec2(static_cast<float>(r.x1), static_cast<float>(r.y1)), true);
}

void Canvas::pop_clip() {
  list(*impl_).PopClipRect();
}

}  // namespace ratchet::render
