// The page's files, compiled into the executable (app/serve/assets, embedded by
// embed_assets.cmake). Requests are answered from this table only: no path from a request ever
// reaches the file system.
#pragma once

#include <cstddef>
#include <span>

namespace ratchet::app::serve {

struct Asset {
  const char* path;  ///< the request path, "/index.html"
  const char* type;  ///< Content-Type
  const unsigned char* data;
  std::size_t size;
};

std::span<const Asset> assets();

}  // namespace ratchet::app::serve
