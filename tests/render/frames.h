// Small hand-built Frames and pixel counting for the renderer tests. Including this file unsets
// DISPLAY before main(): nothing in the renderer may need an X server.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "ratchet/render/canvas.h"
#include "ratchet/sim/frame.h"

namespace ratchet::testing {

inline const bool kDisplayUnset = [] {
  ::unsetenv("DISPLAY");
  ::unsetenv("WAYLAND_DISPLAY");
  return true;
}();

inline ConvexPolygon square(double side) {
  const double h = side / 2;
  const std::vector<Vec2> v{{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  return ConvexPolygon::from_vertices(v).value();
}

/// Grains of one shape at the given centroids, no walls, no contacts.
inline Frame grains_frame(const std::vector<Vec2>& centres, double side = 1.0) {
  Frame f;
  auto shapes = std::make_shared<std::vector<ConvexPolygon>>();
  for (const Vec2& c : centres) {
    shapes->push_back(square(side));
    FrameGrain g;
    g.position = c;
    f.grains.push_back(g);
  }
  f.shapes = shapes;
  return f;
}

inline FrameContact contact(int i, int j, Vec2 point, Vec2 normal, double fn) {
  FrameContact c;
  c.i = i, c.j = j, c.point = point, c.normal = normal.normalized(), c.fn = fn;
  return c;
}

/// Pixels of `img` inside [x0, x1) × [y0, y1) (clipped to the image) for which `pred` holds.
inline int count(const render::Image& img, const std::function<bool(render::Color)>& pred, int x0 = 0,
                 int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0 || x1 > img.width) x1 = img.width;
  if (y1 < 0 || y1 > img.height) y1 = img.height;
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += pred(img.at(x, y));
  return n;
}

/// A fresh directory under the temporary directory, removed with its content at the end of scope.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("ratchet_render_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Within `tol` per channel.
inline bool near(render::Color a, render::Color b, int tol = 2) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

}  // namespace ratchet::testing

namespace ratchet::render {
inline std::ostream& operator<<(std::ostream& os, Color c) {
  return os << "rgba(" << int(c.r) << ", " << int(c.g) << ", " << int(c.b) << ", " << int(c.a) << ")";
}
}  // namespace ratchet::render
