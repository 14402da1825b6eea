// Pixelation (seed report §3): every pixelSize x pixelSize block of the image shows the
// average of the block, as the report's text says. Two post passes, as a GL
// implementation would do it without reading pixelSize^2 texels per pixel:
//
//   // pass 1, into a target of ceil(width / pixelSize) x ceil(height / pixelSize):
//   uniform sampler2D image; uniform int pixelSize;
//   void main() {
//     ivec2 b = ivec2(gl_FragCoord.xy) * pixelSize;   // the block's lower-left pixel
//     vec4 sum = vec4(0); float count = 0;
//     for (int j = 0; j < pixelSize; ++j) for (int i = 0; i < pixelSize; ++i)
//       if (all(lessThan(b + ivec2(i, j), textureSize(image, 0)))) {
//         sum += texelFetch(image, b + ivec2(i, j), 0); count += 1; }
//     mean = sum / count;
//   }
//   // pass 2, full size:
//   uniform sampler2D means;
//   void main() { color = texelFetch(means, ivec2(gl_FragCoord.xy) / pixelSize, 0); }
//
// Blocks start at the lower-left pixel (the seed's int(gl_FragCoord.x) % pixelSize); the
// blocks on the top and right edges may be partial and average what they hold. The seed
// samples one texel per block and adds its offset twice (texCoord + uv).
//
// The anchored mode ("world-anchored", anchored = true) does not swim when the camera
// pans: the frame renders the scene at the block resolution with the projection shifted
// so that the world origin falls on a texel centre (pixelation_snap), then upscales with
// pass 2 alone, so a pan moves the picture by whole blocks.
#pragma once

#include <cmath>

#include "npr/params.h"
#include "rasterizer/program.h"
#include "rasterizer/sampler.h"

namespace xh {

#define XH_PIXELATION_PARAMS(X)                                      \
  X(i32, pixelSize, (9), 1, 64, "block size in pixels")               \
  X(flag, anchored, (false), 0, 1, "render at block resolution, snapped to the world, so pans do not swim")

struct Pixelation {
  static constexpr const char* name = "pixelation";
  XH_PARAMS(XH_PIXELATION_PARAMS)
};

// Pass 1: one fragment per block.
struct PixelationMean {
  Sampler2D image;
  int pixelSize = 9;

  // ---- fragment stage (post) ----
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>& gl,
                          FragmentOutputs<T, 1>& out) const {
    const glm::ivec2 size = textureSize(image, 0);
    const int_t<T> bx = pixel_index(gl.gl_FragCoord.x) * int_t<T>(pixelSize);
    const int_t<T> by = pixel_index(gl.gl_FragCoord.y) * int_t<T>(pixelSize);
    // texelFetch(image, ivec2(bx + i, by + j), 0), read a row of the block's cells at a time
    // where they lie inside the image (sampler.h).
    const TexelCells<T> cells = texelCells<T>(image, bx, by, pixelSize, 0);
    // bx + i < size.x is 1 when clamp(size.x - bx - i, 0, 1) is: an integer in floats
    // (exact below 2^24). Written as selects of 1 and 0 (or compares of ints), the tests
    // were folded into one mask of two compares from different loops, which GCC lowers to
    // 16 scalar compares and branches each (the mean pass took 1.5 times as long).
    const T left_x = to_float(int_t<T>(size.x) - bx), left_y = to_float(int_t<T>(size.y) - by);
    tvec4<T> sum(T(0.0f));
    T count(0.0f);
    for (int j = 0; j < pixelSize; ++j) {
      const T in_y = clamp(left_y - float(j), 0.0f, 1.0f);
      for (int i = 0; i < pixelSize; ++i) {
        const T inside = in_y * clamp(left_x - float(i), 0.0f, 1.0f);  // 1 inside the image, else 0
        sum = sum + cells.fetch(i, j) * inside;
        count = count + inside;
      }
    }
    out.color[0] = sum / max(count, T(1.0f));
  }
};

// Pass 2: every pixel shows its block's mean.
struct PixelationUpscale {
  Sampler2D means;
  int pixelSize = 9;

  // ---- fragment stage (post) ----
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>& gl,
                          FragmentOutputs<T, 1>& out) const {
    out.color[0] = texelFetch<T>(means, block(pixel_index(gl.gl_FragCoord.x)), block(pixel_index(gl.gl_FragCoord.y)), 0);
  }

  // p / pixelSize for 0 <= p < kMaxTextureSize (GLSL's integer division of a pixel
  // index) without an integer division: q = trunc((p + 0.5) * fl(1 / n)). The exact
  // (p + 0.5) / n has floor(p / n) as its integer part and lies at least 0.5 / n >= 2^-7
  // from every integer; the two roundings (of 1 / n, and of the product, each within
  // 2^-24 relative) move it by at most 2^14 * 2^-23 = 2^-9. So truncation lands on
  // floor(p / n) for every p and pixelSize (Filters.PixelationBlockIsTheIntegerDivision checks
  // them all).
  template <class I> XH_INLINE I block(I p) const {
    return to_int((to_float(p) + 0.5f) * (1.0f / float(pixelSize)));
  }
};

// The shift, in normalized device coordinates, that puts the world origin on a texel
// centre of a target of size w x h under the projection PVM: applied as
// clip.xy += shift * clip.w (pixelation_snap_matrix).
inline glm::vec2 pixelation_snap(const glm::mat4& PVM, int w, int h) {
  const glm::vec4 c = PVM * glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  if (!(std::abs(c.w) > 0.0f)) return glm::vec2(0.0f);
  const glm::vec2 win = (glm::vec2(c.x, c.y) / c.w * 0.5f + 0.5f) * glm::vec2(float(w), float(h));
  const glm::vec2 centre = glm::floor(win) + 0.5f;
  return (centre - win) * 2.0f / glm::vec2(float(w), float(h));
}
inline glm::mat4 pixelation_snap_matrix(const glm::mat4& PVM, int w, int h) {
  const glm::vec2 s = pixelation_snap(PVM, w, h);
  glm::mat4 m(1.0f);
  m[3][0] = s.x;
  m[3][1] = s.y;
  return m;
}

}  // namespace xh
