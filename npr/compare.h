// Comparing two renders of one frame (the CPU pipeline against the GL path): how far
// apart they are, where, and whether that is within what the two may legitimately differ
// by (the tolerance table, kGlTolerances).
#pragma once

#include <string>
#include <vector>

#include "rasterizer/texture.h"

namespace xh {

struct ImageDiff {
  int width = 0, height = 0;
  double psnr = 0.0;         // dB over R, G, B (infinity when identical)
  int max_abs = 0;           // largest channel difference, in 1/255 steps
  double mean_abs = 0.0;     // mean channel difference over R, G, B, in 1/255 steps
  uint64_t over_one = 0;     // pixels where some channel differs by more than 1/255
  uint64_t differing = 0;    // pixels where some channel differs at all
  Texture image;             // the difference (see diff_images)

  double over_one_fraction() const { return width && height ? double(over_one) / (double(width) * double(height)) : 0.0; }
  std::string summary() const;  // "PSNR 47.3 dB, max 12/255, mean 0.02/255, 0.10% over 1/255"
};

// Compares two RGBA8 images of one size (throws xh::Error otherwise); alpha is ignored.
// The difference image: a's luminance faded to light grey where the two agree, blue where
// they differ by one step, red (brighter for larger) where by more.
ImageDiff diff_images(const Texture& a, const Texture& b);

// How far the GL path may be from the CPU pipeline, per filter, and why: one row per
// filter; a chain gets the loosest of its filters' rows. Measured on llvmpipe (Mesa
// 22.3, crosshatch compare --all on the teapot, Duck, Suzanne and BoxTextured).
struct GlTolerance {
  std::string filter;       // a filter name, or a chain's name for a combined tolerance
  double min_psnr;          // dB
  double max_over_one;      // fraction of pixels allowed to differ by more than 1/255
  std::string reason;
  bool accepts(const ImageDiff& d) const { return d.psnr >= min_psnr && d.over_one_fraction() <= max_over_one; }
};
const std::vector<GlTolerance>& gl_tolerances();
// A chain's tolerance ("toon+outlines": the loosest of the toon and outlines rows).
GlTolerance gl_tolerance(const std::string& chain);

}  // namespace xh
