// Image files out (see image.h).
#include "io/image.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "io/oiio_module.h"
#include "io/ppm.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

std::string extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// The OpenImageIO module, loaded on first use (oiio_module.h says why). Looked for at
// $CROSSHATCH_OIIO_MODULE, then where the build put it, then beside the executable.
const XhOiioApi& oiio() {
  static const XhOiioApi* api = [] {
    std::vector<std::string> tried;
    if (const char* env = std::getenv("CROSSHATCH_OIIO_MODULE")) tried.push_back(env);
    tried.push_back(CROSSHATCH_OIIO_MODULE);
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    if (n > 0) {
      std::string dir(exe, size_t(n));
      dir = dir.substr(0, dir.find_last_of('/') + 1);
      tried.push_back(dir + "libcrosshatch_oiio.so");
    }
    std::string errors;
    for (const std::string& path : tried) {
      void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!h) {
        errors += (errors.empty() ? "" : "; ") + std::string(dlerror());
        continue;
      }
      auto get = reinterpret_cast<const XhOiioApi* (*)()>(dlsym(h, "xh_oiio_api"));
      const XhOiioApi* a = get ? get() : nullptr;
      if (a && a->version == kXhOiioApiVersion) return a;
      errors += "; " + path + ": not the crosshatch OpenImageIO module of this version";
    }
    throw Error("cannot load the OpenImageIO module (" + errors + ")");
  }();
  return *api;
}

// Pixels from the module as a texture: rows in the module's order (top first) when
// top_first, else flipped so the file's bottom row is row 0.
Texture to_texture(const XhOiioPixels& px, bool top_first, const std::string& what) {
  if (px.width > kMaxTextureSize || px.height > kMaxTextureSize) {
    throw Error(what + ": the image is " + std::to_string(px.width) + "x" + std::to_string(px.height) + ", over " +
                std::to_string(kMaxTextureSize) + " pixels per side");
  }
  Texture t(px.is_float ? Format::rgba32f : Format::rgba8, px.width, px.height);
  const size_t row_bytes = size_t(px.width) * (px.is_float ? 16 : 4);
  for (int y = 0; y < px.height; ++y) {
    const int row = top_first ? y : px.height - 1 - y;
    std::memcpy(t.data() + size_t(row) * size_t(t.pitch()) * (px.is_float ? 16 : 4),
                static_cast<const std::byte*>(px.data) + size_t(y) * row_bytes, row_bytes);
  }
  return t;
}

Texture read_with_module(const char* name, const unsigned char* bytes, size_t size, uint64_t max_pixels, bool top_first,
                         bool keep_float, const std::string& what) {
  XhOiioPixels px;
  char err[512] = "";
  if (oiio().read(name, bytes, size, max_pixels, keep_float, &px, err, sizeof(err)) != 0) {
    for (char& c : err) if (c == '\n') c = ' ';
    throw Error(what + ": cannot read the image (" + err + ")");
  }
  try {
    Texture t = to_texture(px, top_first, what);
    oiio().free_pixels(&px);
    return t;
  } catch (...) {
    oiio().free_pixels(&px);
    throw;
  }
}

}  // namespace

Texture read_image(const std::string& path, uint64_t max_pixels) {
  return read_with_module(path.c_str(), nullptr, 0, max_pixels, false, true, path);
}

Texture decode_texture(const unsigned char* bytes, size_t size, const std::string& what, uint64_t max_pixels) {
  if (size == 0) throw Error(what + ": the image is empty");
  // OIIO picks a reader from the name's extension, then tries the others on the bytes.
  const char* name = size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 ? "image.jpg" : "image.png";
  return read_with_module(name, bytes, size, max_pixels, true, false, what);
}

bool image_extension_supported(const std::string& path) {
  const std::string e = extension(path);
  if (e == ".ppm") return true;
  if (e.empty()) return false;
  // OIIO picks its writer from the extension; ask it without creating a file.
  return oiio().extension_supported(e.substr(1).c_str()) != 0;
}

void write_image(const Texture& image, const std::string& path) {
  const std::string e = extension(path);
  if (e == ".ppm") {
    write_ppm(image, path);
    return;
  }
  if (!image_extension_supported(path)) {
    throw Error(path + ": unknown image extension '" + e + "' (use .png, .exr, .tif, .jpg or .ppm)");
  }
  const int w = image.width(), h = image.height();
  // GL's origin is the lower left; image files start at the top row.
  const bool is_float = image.format() == Format::rgba32f || image.format() == Format::r32f ||
                        image.format() == Format::depth32f;
  const int channels = 4;
  std::vector<float> fpix;
  std::vector<uint8_t> bpix;
  if (is_float) fpix.resize(size_t(w) * h * channels);
  else bpix.resize(size_t(w) * h * channels);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::vec4 c = image.read(x, h - 1 - y);
      const size_t k = (size_t(y) * w + x) * channels;
      for (int ch = 0; ch < channels; ++ch) {
        if (is_float) fpix[k + size_t(ch)] = c[ch];
        else bpix[k + size_t(ch)] = uint8_t(std::lround(std::clamp(c[ch], 0.0f, 1.0f) * 255.0f));
      }
    }
  const std::string tmp = path + ".partial" + e;
  char err[512] = "";
  const int rc = oiio().write(tmp.c_str(), w, h, is_float, is_float ? static_cast<const void*>(fpix.data()) : bpix.data(), err,
                              sizeof(err));
  if (rc != 0 || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    for (char& c : err) if (c == '\n') c = ' ';
    throw Error(path + ": cannot write the image" + (err[0] ? " (" + std::string(err) + ")" : ""));
  }
}

void write_contact_sheet(const std::vector<std::pair<std::string, const Texture*>>& images, const std::string& path) {
  if (images.empty()) throw Error(path + ": a contact sheet needs at least one image");
  const int w = images[0].second->width(), h = images[0].second->height();
  const int n = int(images.size());
  const int cols = int(std::ceil(std::sqrt(double(n))));
  const int rows = (n + cols - 1) / cols;
  const int gap = std::max(4, w / 64), label = std::max(16, h / 10);
  const int cw = w + gap, ch = h + label + gap;
  Texture sheet(Format::rgba8, cols * cw + gap, rows * ch + gap);
  uint32_t* out = sheet.texels<uint32_t>();
  for (int i = 0; i < sheet.pitch() * sheet.height(); ++i) out[i] = 0xFFFFFFFFu;  // white paper
  // Labels are drawn with OIIO into a top-down coverage buffer of the same size, then
  // composited.
  std::vector<float> text(size_t(sheet.width()) * size_t(sheet.height()), 0.0f);
  const char* font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  for (int k = 0; k < n; ++k) {
    const Texture& img = *images[size_t(k)].second;
    if (img.width() != w || img.height() != h) throw Error(path + ": contact sheet images differ in size");
    const int cx = gap + (k % cols) * cw, row = k / cols;
    // Row 0 at the top of the sheet; textures are stored bottom row first.
    const int top = gap + row * ch;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const glm::vec4 c = img.read(x, y);
        const int sy = sheet.height() - 1 - (top + (h - 1 - y));
        uint32_t v = 0xFF000000u;
        for (int q = 0; q < 3; ++q) v |= uint32_t(std::lround(std::clamp(c[q], 0.0f, 1.0f) * 255.0f)) << (8 * q);
        out[size_t(sy) * size_t(sheet.pitch()) + size_t(cx + x)] = v;
      }
    char err[512] = "";
    if (oiio().render_text(text.data(), sheet.width(), sheet.height(), cx + 2, top + h + label * 3 / 4,
                           label * 2 / 3, images[size_t(k)].first.c_str(), font, err, sizeof(err)) != 0) {
      throw Error(path + ": cannot draw the labels (" + std::string(err) + "; is fonts-dejavu-core installed?)");
    }
  }
  for (int y = 0; y < sheet.height(); ++y)
    for (int x = 0; x < sheet.width(); ++x) {
      const float a = text[size_t(y) * size_t(sheet.width()) + size_t(x)];
      if (a <= 0.0f) continue;
      const uint32_t g = uint32_t(std::lround((1.0f - std::min(a, 1.0f)) * 255.0f));
      out[size_t(sheet.height() - 1 - y) * size_t(sheet.pitch()) + size_t(x)] = 0xFF000000u | g | (g << 8) | (g << 16);
    }
  write_image(sheet, path);
}

}  // namespace xh
