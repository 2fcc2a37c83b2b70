// JPEG encoding of the served frames with libjpeg-turbo (its SIMD encoder takes a few ms for a
// 1.3-megapixel frame; stb_image_write's takes several times that).
#pragma once

#include <cstdint>
#include <vector>

namespace ratchet::app::serve {

/// Encodes RGBA pixels (4 bytes each, rows top to bottom; alpha ignored) at `quality` 1..100.
/// Throws std::runtime_error (one line) on a failure of the library.
std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* rgba, int width, int height, int quality);

}  // namespace ratchet::app::serve
