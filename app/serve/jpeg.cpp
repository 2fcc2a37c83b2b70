// libjpeg-turbo through the classic libjpeg API (serve/jpeg.h). libjpeg reports errors through a
// callback that must not return: it jumps back here, and the error becomes an exception outside
// the library's frames.
#include "serve/jpeg.h"

#include <csetjmp>
#include <cstdio>  // before jpeglib.h, which uses FILE without including it
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

// clang-format off
#include <jpeglib.h>
// clang-format on

namespace ratchet::app::serve {

namespace {
struct ErrorManager {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

[[noreturn]] void on_error(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<ErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}
}  // namespace

// Everything the library writes to lives here, on the heap: nothing on this frame changes between
// setjmp() and a longjmp() back to it.
struct Encoder {
  jpeg_compress_struct cinfo{};
  ErrorManager err{};
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  ~Encoder() {
    jpeg_destroy_compress(&cinfo);
    std::free(buffer);
  }
};

std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* rgba, int width, int height, int quality) {
  if (width < 1 || height < 1 || !rgba) throw std::runtime_error("encode_jpeg: empty image");
  const auto e = std::make_unique<Encoder>();
  jpeg_compress_struct* cinfo = &e->cinfo;
  cinfo->err = jpeg_std_error(&e->err.pub);
  e->err.pub.error_exit = on_error;
  if (setjmp(e->err.jump)) throw std::runtime_error(std::string("JPEG encoder: ") + e->err.message);
  jpeg_create_compress(cinfo);
  jpeg_mem_dest(cinfo, &e->buffer, &e->size);
  cinfo->image_width = static_cast<JDIMENSION>(width);
  cinfo->image_height = static_cast<JDIMENSION>(height);
  cinfo->input_components = 4;
  cinfo->in_color_space = JCS_EXT_RGBX;  // libjpeg-turbo: RGBA in, alpha skipped
  jpeg_set_defaults(cinfo);
  jpeg_set_quality(cinfo, quality, TRUE);
  jpeg_start_compress(cinfo, TRUE);
  const std::size_t row = static_cast<std::size_t>(width) * 4;
  while (cinfo->next_scanline < cinfo->image_height) {
    JSAMPROW line = const_cast<JSAMPROW>(rgba + static_cast<std::size_t>(cinfo->next_scanline) * row);
    jpeg_write_scanlines(cinfo, &line, 1);
  }
  jpeg_finish_compress(cinfo);
  return std::vector<std::uint8_t>(e->buffer, e->buffer + e->size);
}

}  // namespace ratchet::app::serve
