// The OpenImageIO calls, in a module loaded on first use (dlopen) instead of linked into
// every program: linking OpenImageIO pulls in about 260 shared libraries (OpenCV, FFmpeg,
// GStreamer, OpenVDB, ...) whose initializers cost 0.5 s at every start, before main —
// in each `crosshatch` run and in each of the test processes. The module's interface is
// plain C (pixels in, pixels out, an error string), so neither side shares C++ types or
// exceptions across the boundary.
#pragma once

#include <cstddef>
#include <cstdint>

extern "C" {

struct XhOiioPixels {
  int width = 0, height = 0, channels = 0;
  int is_float = 0;        // float samples, else 8-bit
  void* data = nullptr;    // width * height * channels samples, top row first; free with free_pixels
};

struct XhOiioApi {
  int version;  // kXhOiioApiVersion
  // Whether OIIO writes files with this extension (without the dot).
  int (*extension_supported)(const char* ext);
  // Writes top-row-first pixels (channels 4) to path. 0 on success, else err is filled.
  int (*write)(const char* path, int width, int height, int is_float, const void* pixels, char* err, size_t errlen);
  // Reads a file (bytes == nullptr) or encoded bytes (name only picks the reader) into
  // out, 4 channels (grey spread, alpha 1 where missing); refuses more than max_pixels
  // from the header. keep_float: float files stay float, else everything is 8-bit.
  int (*read)(const char* name, const unsigned char* bytes, size_t size, uint64_t max_pixels, int keep_float,
              XhOiioPixels* out, char* err, size_t errlen);
  void (*free_pixels)(XhOiioPixels* p);
  // Draws text into a single-channel float coverage image, top row first: one label of
  // size pixels with its baseline at (x, y) per call, fonts from font_path.
  int (*render_text)(float* coverage, int width, int height, int x, int y, int size, const char* text, const char* font_path,
                     char* err, size_t errlen);
};

inline constexpr int kXhOiioApiVersion = 1;

// The module's one export.
const XhOiioApi* xh_oiio_api();
}
