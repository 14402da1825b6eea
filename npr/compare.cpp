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
  // Where the two legitimately differ. Every surface filter shares the first three
  // reasons; measured: teapot 1080p 0-2 pixels over 1/255, Duck 0.007%, BoxTextured 0.16%.
  const std::string shading =
      "the same arithmetic rounded differently in the last bits (llvmpipe's pow, normalize, smoothstep), which moves a "
      "colour by one step except where a threshold (a toon band) falls between the two; pixels whose centre lies on an "
      "edge, which the two rasterizers' tie rules give to different triangles; with a base colour texture, llvmpipe's "
      "level of detail (see hatching)";
  static const std::vector<GlTolerance> table = {
      {"diffuse", 40.0, 0.005, shading},
      {"toon", 40.0, 0.005, shading},
      {"rim", 40.0, 0.005, shading},
      {"gooch", 40.0, 0.005, shading},
      {"hatching", 40.0, 0.15,
       "llvmpipe approximates the level of detail (its log2 of the derivatives' scale), and the hatch tones' mip levels hold "
       "different strokes, so the trilinear weight moves stroke edges by up to 51/255: BoxTextured's flat faces 11% of "
       "pixels over 1/255 at 46.5 dB, the teapot 1.4% at 55 dB. With the level computed in the shader (textureLod of "
       "GL's log2 of rho) the teapot falls to 0.004%: the rest is filter weights"},
      {"outlines", 30.0, 0.005,
       "llvmpipe draws a wide line as a quad of the line's width around it, GL 4.5 §14.5.2.1 (the CPU) as runs of w pixels "
       "across it: the two differ at line ends and where lines turn (teapot 1080p: 59 pixels); one-pixel lines agree but "
       "for ties. Those pixels are ink against paper, 255 steps each, so the PSNR falls with the image's size for the same "
       "few pixels: 48-51 dB on the teapot at 1080p, 34-40 dB at 128x96 to 400x300 (9-53 pixels)"},
      {"sobel", 30.0, 0.005,
       "a one-step colour difference under the kernel can cross the edge threshold and ink a pixel on one side only "
       "(Suzanne: 0.013%, BoxTextured: 0.028% at 800x600): most often over a texture's own edges, where llvmpipe's level "
       "of detail moves the colour. Those pixels are ink against the image, up to 214 steps, so as with outlines the "
       "PSNR falls with the image's size: BoxTextured's gooch+sobel is 41 dB at 800x600 and 37.6 dB at 400x300 (70 "
       "pixels)"},
      {"pixelation", 20.0, 0.01,
       "block means of the image below it: its differences, averaged; anchored, the passes below run at the block "
       "resolution, where each differing pixel (a line end) becomes a pixelSize x pixelSize block: 3 pixels at 45x34 "
       "are 243 at 400x300, 28 dB"},
  };
  return table;
}

GlTolerance gl_tolerance(const std::string& chain) {
  GlTolerance t{chain, 1000.0, 0.0, ""};
  size_t start = 0;
  while (true) {
    const size_t plus = chain.find('+', start);
    const std::string f = chain.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    bool found = false;
    for (const GlTolerance& row : gl_tolerances()) {
      if (row.filter != f) continue;
      t.min_psnr = std::min(t.min_psnr, row.min_psnr);
      t.max_over_one = std::max(t.max_over_one, row.max_over_one);
      t.reason += (t.reason.empty() ? "" : "; ") + f + ": " + row.reason;
      found = true;
    }
    if (!found) throw Error("compare: no GL tolerance for filter '" + f + "'");
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return t;
}

}  // namespace xh
