// Sobel edges (seed report §7): a post pass; the 3x3 Sobel kernel over an earlier pass's
// target, thresholded into ink lines laid over the shaded image.
//
//   uniform sampler2D image;      // the shaded colour (source = color)
//   uniform sampler2D gbuffer;    // normal.xyz, distance.w (source = normal, depth)
//   // n[0..8]: the 3x3 neighbourhood, bottom row first (n[4] is the pixel)
//   vec4 sobel_edge_h = n[2] + (2.0*n[5]) + n[8] - (n[0] + (2.0*n[3]) + n[6]);
//   vec4 sobel_edge_v = n[0] + (2.0*n[1]) + n[2] - (n[6] + (2.0*n[7]) + n[8]);
//   vec4 sobel = sqrt((sobel_edge_h * sobel_edge_h) + (sobel_edge_v * sobel_edge_v));
//   overlay: color = mix(image, ink, step(threshold, length(sobel.rgb)))
//   else:    color = vec4(1.0 - sobel.rgb, 1.0)        // the seed's look
//
// The neighbourhood is read with texelFetch at clamped coordinates (GL's clamp-to-edge),
// so the image border is not an edge. The seed builds n[] from texture() at texCoord
// offsets and says its Sobel stayed broken; this one is exact per texel. For source =
// depth the kernel sees only the w channel, for normal only xyz.
#pragma once

#include "npr/params.h"
#include "rasterizer/program.h"
#include "rasterizer/sampler.h"

namespace xh {

#define XH_SOBEL_PARAMS(X)                                                                        \
  X(choice, source, (0), 0, 0, "color|normal|depth: the target the kernel runs over")           \
  X(f32, threshold, (0.4f), 0, 16, "edge strength from which a pixel is inked (overlay)")       \
  X(color, ink, (0.0f, 0.0f, 0.0f), 0, 1, "line colour (overlay)")                              \
  X(flag, overlay, (true), 0, 1, "ink over the shaded image; false: the seed's 1 - |sobel| alone")

struct Sobel {
  static constexpr const char* name = "sobel";
  XH_PARAMS(XH_SOBEL_PARAMS)
  Sampler2D image;    // the shaded colour (always: overlay draws over it)
  Sampler2D gbuffer;  // normal + distance, for source = normal or depth

  // ---- fragment stage (post) ----
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>& gl,
                          FragmentOutputs<T, 1>& out) const {
    const Sampler2D& src = source == 0 ? image : gbuffer;
    const int_t<T> x = pixel_index(gl.gl_FragCoord.x), y = pixel_index(gl.gl_FragCoord.y);
    tvec4<T> n[9];
    texelFetch3x3(src, x, y, 0, n);
    if (source == 1) {  // normals: xyz only
      for (tvec4<T>& v : n) v.w = T(0.0f);
    } else if (source == 2) {  // distance: w only
      for (tvec4<T>& v : n) v = tvec4<T>(v.w, v.w, v.w, T(0.0f));
    }
    const tvec4<T> sobel_edge_h = n[2] + (n[5] * 2.0f) + n[8] - (n[0] + (n[3] * 2.0f) + n[6]);
    const tvec4<T> sobel_edge_v = n[0] + (n[1] * 2.0f) + n[2] - (n[6] + (n[7] * 2.0f) + n[8]);
    const tvec4<T> s2 = sobel_edge_h * sobel_edge_h + sobel_edge_v * sobel_edge_v;
    const tvec3<T> sobel(sqrt(s2.x), sqrt(s2.y), sqrt(s2.z));
    if (overlay) {
      const tvec4<T> base = texelFetch<T>(image, x, y, 0);
      const T strength = source == 2 ? sobel.x : length(sobel);
      const T inked = step(threshold, strength);
      out.color[0] = tvec4<T>(mix(base.xyz(), tvec3<T>(ink), inked), T(1.0f));
    } else {
      out.color[0] = tvec4<T>(T(1.0f) - sobel.x, T(1.0f) - sobel.y, T(1.0f) - sobel.z, T(1.0f));
    }
  }
};

}  // namespace xh
