// The OpenImageIO module (see oiio_module.h): everything that touches OIIO.
#include "io/oiio_module.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace {

int fail(char* err, size_t n, const std::string& what) {
  if (n) std::snprintf(err, n, "%s", what.c_str());
  return 1;
}

int extension_supported(const char* ext) { return OIIO::ImageOutput::create(ext) != nullptr; }

int write(const char* path, int w, int h, int is_float, const void* pixels, char* err, size_t n) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return fail(err, n, "no writer for this extension");
  OIIO::ImageSpec spec(w, h, 4, is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  spec.attribute("Software", "crosshatch");
  bool ok = out->open(path, spec);
  if (ok) ok = out->write_image(is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8, pixels);
  const std::string why = ok ? "" : out->geterror();
  ok = out->close() && ok;
  return ok ? 0 : fail(err, n, why.empty() ? "the write failed" : why);
}

int read(const char* name, const unsigned char* bytes, size_t size, uint64_t max_pixels, int keep_float, XhOiioPixels* px,
         char* err, size_t n) {
  OIIO::Filesystem::IOMemReader mem(bytes, size);
  auto in = OIIO::ImageInput::open(name, nullptr, bytes ? &mem : nullptr);
  if (!in) return fail(err, n, OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  const int w = spec.width, h = spec.height, nc = spec.nchannels;
  if (w < 1 || h < 1 || nc < 1) return fail(err, n, "the image has no pixels");
  if (uint64_t(w) * uint64_t(h) > max_pixels) {
    return fail(err, n, "the image is " + std::to_string(w) + "x" + std::to_string(h) + ", over the limit of " +
                            std::to_string(max_pixels) + " pixels");
  }
  const bool is_float = keep_float && (spec.format == OIIO::TypeDesc::FLOAT || spec.format == OIIO::TypeDesc::HALF);
  const int ch = std::min(nc, 4);
  const size_t bytes_per = is_float ? 4 : 1;
  std::string buf(size_t(w) * size_t(h) * size_t(ch) * bytes_per, '\0');
  if (!in->read_image(0, 0, 0, ch, is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8, buf.data())) {
    return fail(err, n, in->geterror());
  }
  in->close();
  auto* out = static_cast<unsigned char*>(std::malloc(size_t(w) * size_t(h) * 4 * bytes_per));
  if (!out) return fail(err, n, "out of memory");
  for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
    for (int q = 0; q < 4; ++q) {
      // Grey (and grey + alpha) spread to RGB; alpha 1 where there is none.
      int src = ch >= 3 ? q : (q < 3 ? 0 : 1);
      if (q == 3 && (ch == 1 || ch == 3)) src = -1;
      unsigned char* d = out + (i * 4 + size_t(q)) * bytes_per;
      if (src < 0 || src >= ch) {
        if (is_float) {
          const float v = q == 3 ? 1.0f : 0.0f;
          std::memcpy(d, &v, 4);
        } else {
          *d = q == 3 ? 255 : 0;
        }
      } else {
        std::memcpy(d, buf.data() + (i * size_t(ch) + size_t(src)) * bytes_per, bytes_per);
      }
    }
  }
  px->width = w;
  px->height = h;
  px->channels = 4;
  px->is_float = is_float;
  px->data = out;
  return 0;
}

void free_pixels(XhOiioPixels* p) {
  std::free(p->data);
  p->data = nullptr;
}

int render_text(float* coverage, int w, int h, int x, int y, int size, const char* text, const char* font, char* err, size_t n) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(w, h, 1, OIIO::TypeDesc::FLOAT), coverage);
  if (!OIIO::ImageBufAlgo::render_text(buf, x, y, text, size, font)) return fail(err, n, buf.geterror());
  return 0;
}

const XhOiioApi kApi = {kXhOiioApiVersion, extension_supported, write, read, free_pixels, render_text};

}  // namespace

extern "C" __attribute__((visibility("default"))) const XhOiioApi* xh_oiio_api() { return &kApi; }
