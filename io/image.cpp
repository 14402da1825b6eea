// Image files out (see image.h).
#include "io/image.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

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

}  // namespace

bool image_extension_supported(const std::string& path) {
  const std::string e = extension(path);
  if (e == ".ppm") return true;
  if (e.empty()) return false;
  // OIIO picks its writer from the extension; ask it without creating a file.
  return OIIO::ImageOutput::create(e.substr(1)) != nullptr;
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
  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) throw Error(path + ": cannot write " + e + " files");
  OIIO::ImageSpec spec(w, h, channels, is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  spec.attribute("Software", "crosshatch");
  bool ok = out->open(tmp, spec);
  if (ok) ok = is_float ? out->write_image(OIIO::TypeDesc::FLOAT, fpix.data()) : out->write_image(OIIO::TypeDesc::UINT8, bpix.data());
  const std::string why = ok ? "" : out->geterror();
  ok = out->close() && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write the image" + (why.empty() ? "" : " (" + why + ")"));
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
  // Labels are drawn with OIIO into a top-down buffer of the same size, then composited.
  OIIO::ImageBuf text(OIIO::ImageSpec(sheet.width(), sheet.height(), 1, OIIO::TypeDesc::FLOAT));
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
    if (!OIIO::ImageBufAlgo::render_text(text, cx + 2, top + h + label * 3 / 4, images[size_t(k)].first, label * 2 / 3, font)) {
      throw Error(path + ": cannot draw the labels (" + text.geterror() + "; is fonts-dejavu-core installed?)");
    }
  }
  for (int y = 0; y < sheet.height(); ++y)
    for (int x = 0; x < sheet.width(); ++x) {
      float a = 0.0f;
      text.getpixel(x, y, &a, 1);
      if (a <= 0.0f) continue;
      const uint32_t g = uint32_t(std::lround((1.0f - std::min(a, 1.0f)) * 255.0f));
      out[size_t(sheet.height() - 1 - y) * size_t(sheet.pitch()) + size_t(x)] = 0xFF000000u | g | (g << 8) | (g << 16);
    }
  write_image(sheet, path);
}

}  // namespace xh
