// Image comparison and the GL tolerance table (compare.h).
#include "npr/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "rasterizer/error.h"

namespace xh {

std::string ImageDiff::summary() const {
  char b[160];
  if (std::isinf(psnr)) {
    std::snprintf(b, sizeof(b), "identical");
  } else {
    std::snprintf(b, sizeof(b), "PSNR %.1f dB, max %d/255, mean %.3f/255, %.3f%% over 1/255 (%llu px)", psnr, max_abs, mean_abs,
                  100.0 * over_one_fraction(), static_cast<unsigned long long>(over_one));
  }
  return b;
}

ImageDiff diff_images(const Texture& a, const Texture& b) {
  if (a.format() != Format::rgba8 || b.format() != Format::rgba8) throw Error("compare: both images must be RGBA8");
  if (a.width() != b.width() || a.height() != b.height()) {
    throw Error("compare: the images differ in size (" + std::to_string(a.width()) + "x" + std::to_string(a.height()) + " and " +
                std::to_string(b.width()) + "x" + std::to_string(b.height()) + ")");
  }
  ImageDiff d;
  d.width = a.width();
  d.height = a.height();
  d.image = Texture(Format::rgba8, d.width, d.height);
  uint64_t sum_abs = 0, sum_sq = 0;
  for (int y = 0; y < d.height; ++y) {
    const uint8_t* pa = a.texels<uint8_t>() + size_t(y) * size_t(a.pitch()) * 4;
    const uint8_t* pb = b.texels<uint8_t>() + size_t(y) * size_t(b.pitch()) * 4;
    uint8_t* po = d.image.texels<uint8_t>() + size_t(y) * size_t(d.image.pitch()) * 4;
    for (int x = 0; x < d.width; ++x, pa += 4, pb += 4, po += 4) {
      int m = 0;
      for (int c = 0; c < 3; ++c) {
        const int diff = std::abs(int(pa[c]) - int(pb[c]));
        m = std::max(m, diff);
        sum_abs += uint64_t(diff);
        sum_sq += uint64_t(diff * diff);
      }
      d.max_abs = std::max(d.max_abs, m);
      if (m > 0) ++d.differing;
      if (m > 1) ++d.over_one;
      if (m == 0) {
        const int luma = (pa[0] * 77 + pa[1] * 150 + pa[2] * 29) >> 8;
        const uint8_t g = uint8_t(192 + luma / 4);
        po[0] = po[1] = po[2] = g;
      } else if (m == 1) {
        po[0] = 0, po[1] = 64, po[2] = 255;
      } else {
        po[0] = uint8_t(std::min(255, 128 + m * 4)), po[1] = 0, po[2] = 0;
      }
      po[3] = 255;
    }
  }
  const double n = 3.0 * double(d.width) * double(d.height);
  d.mean_abs = n > 0 ? double(sum_abs) / n : 0.0;
  const double mse = n > 0 ? double(sum_sq) / n : 0.0;
  d.psnr = mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity();
  return d;
}

const std::vector<GlTolerance>& gl_tolerances() {
  static const std::vector<GlTolerance> table = {
      {"default", 40.0, 0.002, "shader arithmetic: llvmpipe's pow, normalize and division round differently from IEEE float in "
                               "the last bits, which moves a colour by one step at most except where a threshold (a toon band, a "
                               "Sobel or rim threshold) falls between the two values"},
  };
  return table;
}

const GlTolerance& gl_tolerance(const std::string& chain) {
  for (const GlTolerance& t : gl_tolerances()) {
    if (chain == t.chain) return t;
  }
  return gl_tolerances().front();
}

}  // namespace xh
