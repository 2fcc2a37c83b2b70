// PNG output: stb_image_write's encoder with zlib's deflate (≈ 4× faster than stb's own), written
// atomically. The same image and options always give the same bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "ratchet/render/canvas.h"

namespace ratchet::render {

struct PngOptions {
  /// zlib level, 1 (fastest) .. 9 (smallest). 6 is zlib's default; frames of flat colours compress
  /// well at any level, so sequences can use 1–3.
  int level = 6;
};

/// The PNG file's bytes. An opaque image (every alpha 255) is stored as RGB, otherwise RGBA.
/// Throws RenderError on an empty or inconsistent image.
std::vector<std::uint8_t> encode_png(const Image& image, const PngOptions& options = {});

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a partial file. Throws RenderError with the path and the reason.
void write_file_atomic(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes);

/// encode_png + write_file_atomic.
void write_png(const std::filesystem::path& path, const Image& image, const PngOptions& options = {});

}  // namespace ratchet::render
