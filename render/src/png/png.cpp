// PNG encoding (stb_image_write, zlib deflate) and atomic files. This is the one translation unit
// with STB_IMAGE_WRITE_IMPLEMENTATION; it is static here, so it does not clash with the copy inside
// Debian's libstb that ImGui links.
#include "ratchet/render/png.h"

#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>

namespace {
thread_local int t_zlib_level = 6;  // the level of the encode_png() running on this thread

// stb calls this for the IDAT stream; it frees the result with STBIW_FREE (free).
unsigned char* zlib_compress(unsigned char* data, int length, int* out_length, int /*stb quality*/) {
  uLongf size = compressBound(static_cast<uLong>(length));
  auto* out = static_cast<unsigned char*>(std::malloc(size));
  if (!out) return nullptr;
  if (compress2(out, &size, data, static_cast<uLong>(length), t_zlib_level) != Z_OK) {
    std::free(out);
    return nullptr;
  }
  *out_length = static_cast<int>(size);
  return out;
}
}  // namespace

#define STBIW_ZLIB_COMPRESS zlib_compress
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#include <stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

// Rows unfiltered (PNG filter 0) rather than stb's per-row choice among the five filters: for
// rendered flat-colour images deflate finds longer matches in raw pixels, so the files come out
// smaller (~15 % on a 400-grain frame) and the encoder skips five trial filterings per row. Set
// once, before any thread can encode.
[[maybe_unused]] static const bool kFilterNone = (stbi_write_force_png_filter = 0, true);

namespace ratchet::render {

namespace {
void append(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(context);
  const auto* p = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), p, p + size);
}
}  // namespace

std::vector<std::uint8_t> encode_png(const Image& image, const PngOptions& options) {
  const std::size_t n = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  if (image.width < 1 || image.height < 1 || image.rgba.size() != n * 4)
    throw RenderError("encode_png: image of " + std::to_string(image.width) + " x " +
                      std::to_string(image.height) + " pixels with " + std::to_string(image.rgba.size()) +
                      " bytes");
  if (options.level < 1 || options.level > 9)
    throw RenderError("encode_png: zlib level " + std::to_string(options.level) + " is not in 1..9");
  bool opaque = true;
  for (std::size_t k = 3; k < image.rgba.size() && opaque; k += 4) opaque = image.rgba[k] == 255;
  // Opaque images as RGB: a quarter fewer bytes to filter and deflate.
  std::vector<std::uint8_t> rgb;
  const std::uint8_t* pixels = image.rgba.data();
  int channels = 4;
  if (opaque) {
    rgb.resize(n * 3);
    for (std::size_t k = 0; k < n; ++k) std::memcpy(&rgb[3 * k], &image.rgba[4 * k], 3);
    pixels = rgb.data();
    channels = 3;
  }
  std::vector<std::uint8_t> out;
  out.reserve(n / 4);
  t_zlib_level = options.level;
  const int ok = stbi_write_png_to_func(append, &out, image.width, image.height, channels, pixels,
                                        image.width * channels);
  if (!ok) throw RenderError("encode_png: the encoder failed (out of memory?)");
  return out;
}

void write_file_atomic(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  const auto fail = [&](const std::string& what, int err) {
    std::remove(tmp.c_str());
    throw RenderError("cannot write " + path.string() + ": " + what + ": " + std::strerror(err));
  };
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail("open", errno);
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int write_err = errno;
  if (std::fclose(f) != 0 || !written) fail("write", written ? errno : write_err);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail("rename", ec.value());
}

void write_png(const std::filesystem::path& path, const Image& image, const PngOptions& options) {
  write_file_atomic(path, encode_png(image, options));
}

}  // namespace ratchet::render
